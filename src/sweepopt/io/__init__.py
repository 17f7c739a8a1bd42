"""Readers and writers: maps, instances, plans, published benchmark formats."""

from .maps import load_map, parse_ascii, parse_movingai

__all__ = ["load_map", "parse_ascii", "parse_movingai"]
