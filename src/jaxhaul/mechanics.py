"""The mechanics stage in full: Lagrangian systems, the autodiff Euler-Lagrange normal form,
holonomic and nonholonomic constraints, coordinate suspension and virtual work (docs/models.md,
docs/constraints.md). `jaxhaul` itself has the names a user's own vehicle needs."""

from ._mechanics.constraints import (
    AbstractConstrainedSystem as AbstractConstrainedSystem,
    constrained_accelerations as constrained_accelerations,
    constrained_normal_form as constrained_normal_form,
    ConstrainedNormalForm as ConstrainedNormalForm,
    constraint_forces as constraint_forces,
    constraint_residual as constraint_residual,
    project_velocities as project_velocities,
)
from ._mechanics.euler_lagrange import (
    accelerations as accelerations,
    generalized_force_balance as generalized_force_balance,
    mass_matrix as mass_matrix,
    normal_form as normal_form,
    NormalForm as NormalForm,
    total_energy as total_energy,
    vector_field as vector_field,
)
from ._mechanics.suspend import SuspendedSystem as SuspendedSystem, suspend as suspend
from ._mechanics.system import AbstractLagrangianSystem as AbstractLagrangianSystem
from ._mechanics.virtual_work import (
    deflection_jacobians as deflection_jacobians,
    deflection_rate as deflection_rate,
    virtual_work as virtual_work,
)
