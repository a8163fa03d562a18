"""certify: certificates for hierarchical (switched) controllers built on navigation functions.

The pipeline (one direction): spec (TOML) -> System -> obligations -> engines ->
certificate -> kernel -> verdict -> report.  Only `certify.kernel` may say PROVED.
"""

__version__ = "0.1.0"
