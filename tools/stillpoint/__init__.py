"""Stillpoint's Python tools: one `stillpoint` command around the `stillpoint-slam` binary."""

__version__ = "0.1.0"
