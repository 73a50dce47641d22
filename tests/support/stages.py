"""Pass-through pipeline stages for the tests: `Keep` records every value at its place and passes it on."""


class Keep:
    """A pipeline stage that keeps every value passing at its place (poses after the skeleton, feature
    ticks after the features) and passes it on."""

    def __init__(self, name: str = "keep") -> None:
        self.name = name
        self.values: list = []

    def process(self, value):
        self.values.append(value)
        return value

    def close(self) -> None:
        pass
