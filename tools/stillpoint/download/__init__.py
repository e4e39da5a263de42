"""Public datasets: the catalogue (`stillpoint dataset list`) and resumable, checked downloads
(`stillpoint dataset get`)."""
