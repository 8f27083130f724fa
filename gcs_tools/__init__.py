"""Ground-station tools (CLI monitor, params, log reports)."""
