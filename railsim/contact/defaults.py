"""Default constants of the wheel–rail contact, in one place.

They are the paper's vehicle's values (``modelgen/vehicles/paper.toml``:
``r_0``, ``N_0``, ``E_mod``, ``nu``; a test keeps them equal) and serve as
the defaults of the contact functions called on their own; a vehicle passes
its own parameters.
"""

#: Young's modulus of wheel and rail steel [Pa].
YOUNG_MODULUS = 2.1e11
#: Poisson's ratio of wheel and rail steel [-].
POISSON = 0.3
#: Nominal rolling radius of the wheel [m] (paper, Table 5: r_0).
NOMINAL_RADIUS = 0.43
#: Reference normal load of the contact tables [N]: the static wheel load (M_c + 2 M_f + 4 M_w) g / 8.
NORMAL_LOAD = 66150.0
#: Half the lateral distance of the contact points of the centred wheelset [m] (paper, Table 5: a_0).
HALF_GAUGE = 0.7465
