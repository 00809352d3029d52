"""Runs of the graph: processes, private domains, parameter files, supervision, the summary,
golden bags, replay and play, and the refresh of docs/REPRODUCTION.md."""
