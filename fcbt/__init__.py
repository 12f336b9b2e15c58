"""fcbt: FlowControl behaviour trees — one-shot imitation by optical-flow visual servoing."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("fcbt")
except PackageNotFoundError:
    __version__ = "0.0.0+unknown"
