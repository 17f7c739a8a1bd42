"""Surveillance by spanning-tree coverage (work in progress: the pipeline lands here)."""

__all__ = ["cover"]


def cover(*args, **kwargs):  # replaced by the pipeline
    raise NotImplementedError
