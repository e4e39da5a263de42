"""Looking at runs: a rerun recording of a finished run (`stillpoint view`) and, from the same
run folders, the self-contained HTML report (`stillpoint report`)."""
