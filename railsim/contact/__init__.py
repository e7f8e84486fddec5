"""Wheel–rail contact: profiles, rigid contact geometry, Hertz, Kalker, conicity, tables.

Modules: :mod:`~railsim.contact.profile` (the wheel and rail profile
classes, canting, the rail's own inclination),
:mod:`~railsim.contact.standard_profiles` (S1002, 60E1, conical),
:mod:`~railsim.contact.profile_io` (file readers, profiles by name),
:mod:`~railsim.contact.flanged_cone` (a conical tread with the
S1002 flange, ``flanged-cone:<lambda>``), :mod:`~railsim.contact.geometry`
(contact points, rolling radii, angles, roll and height of the wheelset,
curvatures), :mod:`~railsim.contact.hertz` (semi-axes),
:mod:`~railsim.contact.kalker` (creep coefficients),
:mod:`~railsim.contact.conicity` (EN 15302 equivalent conicity),
:mod:`~railsim.contact.tables` (runtime tables of the compiled vehicle) and
:mod:`~railsim.contact.pair` (named pairs, memoised).
"""

from railsim.contact.conicity import conicity_curve, equivalent_conicity
from railsim.contact.flanged_cone import flanged_cone
from railsim.contact.geometry import ContactGeometry, Track, contact_geometry, geometry_table
from railsim.contact.pair import profile_pair
from railsim.contact.profile_io import load_profile
from railsim.contact.tables import ContactTable, conical_table

__all__ = [
    "ContactGeometry",
    "ContactTable",
    "Track",
    "conical_table",
    "conicity_curve",
    "contact_geometry",
    "equivalent_conicity",
    "flanged_cone",
    "geometry_table",
    "load_profile",
    "profile_pair",
]
