"""The compiled core: kernels without validation, their array layouts and status codes.

The per-sample kernels are compiled; what runs once per call on a whole batch (the legs of many
poses, the workspace check of a path, the leg clearance) is numpy (``legs_numpy``, ``workspace``).

Private: the public modules (:mod:`etzd.kinematics`, :mod:`etzd.simulate`, ...) validate their
arguments and delegate here.  Every offset into a flat array that a kernel shares with another
module is named once, in ``etzd._core.layout``.
"""
