"""The physics of airsusp-fmu: the single source of truth, standard library only.

This package runs inside every FMU (bundled by ``build_fmus.py`` under the name
``airsusp_physics``) and in the user's Python. It must import nothing outside
the standard library and use only relative imports.
"""
__version__ = "0.1.0"

from .architectures import ARCHITECTURES, Link, Network, bpr_network, fav_network, network_for
from .assemblies import PassiveQuarterCar, QuarterCar, Strut, end_stop_for
from .two_mass import QuarterCar2
from .body import SprungBody, SprungBodyParams, cosine_bump
from .components import Chamber, EndStop, LaminarPipe, LinearResistance, Orifice, Tyre, reservoir
from .outputs import OUTPUT_RANGES, RangeWatch
from .errors import (AirsuspError, InputError, IntegrationError, ParameterError, StrokeLimitError,
                     Violation)
from .params import (BPRParams, BPRParams2, FAVParams, FAVParams2, PassiveParams, PassiveParams2,
                     RESISTANCE_LAMINAR, RESISTANCE_LINEAR, RESISTANCE_NAMES, RESISTANCE_ORIFICE, levelling_violations, pipe_diameter_for)
from .thermal import sutherland_viscosity, transition_h_w, wall_areas, wall_temperature
from .table1 import (bpr_coefficients, bpr_section5, chi_star, fav_coefficients, fav_section5, h_star,
                     lambda_from_h_star, passive_coefficients, psi_star)

__all__ = [n for n in dir() if not n.startswith("_")]
