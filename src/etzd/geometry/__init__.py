"""The Stewart platform model: an immutable description of a 6-6 hexapod.

Frames (paper Appendix): {O1} fixed to the base with its origin at the base
centre; {O2} fixed to the mobile platform with its origin at the platform
centre, which sits at ``c_home = [0, 0, home_height]`` in the home pose.
Leg ``i`` joins base joint ``a_i`` (in {O1}) to platform joint ``b'_i`` (in {O2}).

The modules behind this package: ``_platform`` (the :class:`StewartPlatform` class), ``_fields`` (the
checks of its fields), ``_symmetric`` (the zig-zag layout and the default geometry) and ``_files``
(platform TOML files in and out).
"""

from __future__ import annotations

from ._fields import MAX_FK_ITERATIONS as MAX_FK_ITERATIONS
from ._fields import MAX_FK_TOLERANCE as MAX_FK_TOLERANCE
from ._files import MAX_PLATFORM_FILE_BYTES as MAX_PLATFORM_FILE_BYTES
from ._platform import StewartPlatform

__all__ = ["StewartPlatform"]

# Pickles name a class by its module: the platform is named here, where it is imported from.
StewartPlatform.__module__ = __name__
