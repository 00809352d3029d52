"""Questions asked of many runs: campaign files, running them into Parquet, the sweeps (delay
search, fault envelope) and control laws side by side."""
