"""Placeholder (written next)."""


def main() -> None:
    raise SystemExit(0)
