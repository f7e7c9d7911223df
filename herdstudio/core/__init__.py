"""The headless core: plain functions and small data types over numpy; never imports Qt."""
