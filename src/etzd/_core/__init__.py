"""The compiled core: kernels without validation, their array layouts and status codes.

Private: the public modules (:mod:`etzd.kinematics`, :mod:`etzd.simulate`, ...) validate their
arguments and delegate here.  Every offset into a flat array that a kernel shares with another
module is named once, in ``etzd._core.layout``.
"""
