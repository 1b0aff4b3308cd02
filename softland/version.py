"""The version of softland, in one place: the package, every CLI's --version and the CHANGELOG say it."""

__version__ = "0.3.0.dev0"  # the CHANGELOG's Unreleased; a release drops .dev0 and is tagged
