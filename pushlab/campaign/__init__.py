"""Campaigns: many trials from a YAML config, on local processes or a Ray cluster, journalled
so a killed campaign resumes, exported to Parquet and reported (README "Campaigns")."""
