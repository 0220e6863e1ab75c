"""Launcher scripts and shared robot description for the follower graph."""
