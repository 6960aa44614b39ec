"""The oracle suite's checks: one `check_<name>.py` per check."""
