"""The seed-002 bench stand: a quarter car standing on a support that moves up and down."""

from .quarter_car import QuarterCar


class QuarterBench(QuarterCar):
    """A quarter car on the bench of seed 002 (its Figure 2): the support under the tire moves
    h(t) = A sin(2π f t), amplitude A and frequency f set by the bench (`jaxhaul bench`).

    The vehicle is the quarter car, with the same parameters and defaults (a passenger-car
    corner); only the excitation differs. The tire is unilateral by default: it cannot pull the
    wheel down, so the wheel separates from the support when the contact force would go
    negative (the seed's criterion: wheel centre to support distance R above the static R0).
    """
