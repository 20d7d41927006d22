"""Offline data sets (JSON) read by the offline providers."""
