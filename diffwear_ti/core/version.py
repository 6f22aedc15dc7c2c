"""The release of the package."""

VERSION = "0.1.0"
