"""Independent certificate checker for tsfmu designs (issue 9), written from the paper and
docs/certificate.md: `check(model.toml, design.json)` and `certify_gains(model.toml, ...)`."""
from .certify import certify_gains
from .core import Result, check

__all__ = ["check", "certify_gains", "Result"]
