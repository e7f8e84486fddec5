"""The vehicle as a compiled model with its runtime inputs, and what its states and channels are.

Owns: :mod:`~railsim.model.vehicle` (loading the compiled vehicle, its
parameters, contact table and aerodynamic mode as immutable values),
:mod:`~railsim.model.parameters` (physical checks of parameter values),
:mod:`~railsim.model.state_roles` (the declared roles of states and bodies)
and :mod:`~railsim.model.output_channels` (what each output channel is).
May import: :mod:`modelgen`, :mod:`railsim.contact` and the shared modules
(:mod:`railsim.errors`, :mod:`railsim.units`, :mod:`railsim.limits`).
"""
