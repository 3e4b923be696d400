"""CLI command group (not yet implemented)."""


def register(sub) -> None:  # pragma: no cover - placeholder until the group lands
    return None
