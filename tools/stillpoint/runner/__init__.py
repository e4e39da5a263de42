"""Work that reads and writes files or runs processes, as typed functions the CLI and tests call:
evaluation of a run (files in, metrics.json and plots out) and benchmark matrices (estimator
processes). `core/` stays pure (arrays in, numbers out), `io/` holds the formats, `cli/` only
parses arguments (DESIGN §6)."""
