"""The version of softland, in one place: the package, every CLI's --version and the CHANGELOG say it."""

__version__ = "0.2.0"
