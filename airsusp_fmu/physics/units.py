"""FMI 2.0 unit definitions for every unit the FMUs declare (standard library only).

``UNITS[name] = (base-unit exponents, {display unit: (factor, offset)})`` with
display = factor * value + offset, as in the FMI 2.0 ``DisplayUnit`` element.
"""
import math

UNITS = {
    "1": ({}, {}),
    "m": ({"m": 1}, {"mm": (1000.0, 0.0), "cm": (100.0, 0.0)}),
    "m/s": ({"m": 1, "s": -1}, {"mm/s": (1000.0, 0.0)}),
    "m/s2": ({"m": 1, "s": -2}, {}),
    "N": ({"kg": 1, "m": 1, "s": -2}, {"kN": (1e-3, 0.0)}),
    "N/s": ({"kg": 1, "m": 1, "s": -3}, {"kN/s": (1e-3, 0.0)}),
    "N/m": ({"kg": 1, "s": -2}, {"kN/m": (1e-3, 0.0)}),
    "N/m3": ({"kg": 1, "m": -2, "s": -2}, {}),
    "N.s/m": ({"kg": 1, "s": -1}, {}),
    "Pa": ({"kg": 1, "m": -1, "s": -2}, {"bar": (1e-5, 0.0), "kPa": (1e-3, 0.0)}),
    "kg": ({"kg": 1}, {}),
    "kg/s": ({"kg": 1, "s": -1}, {"g/s": (1000.0, 0.0)}),
    "m2": ({"m": 2}, {"cm2": (1e4, 0.0)}),
    "m3": ({"m": 3}, {"L": (1000.0, 0.0)}),
    "K": ({"K": 1}, {"degC": (1.0, -273.15)}),
    "rad/s": ({"rad": 1, "s": -1}, {"Hz": (1.0 / (2.0 * math.pi), 0.0)}),
    "Pa.s/kg": ({"m": -1, "s": -1}, {}),
    "J/(kg.K)": ({"m": 2, "s": -2, "K": -1}, {}),
    "Pa.s": ({"kg": 1, "m": -1, "s": -1}, {}),
    "m3/(s.Pa)": ({"kg": -1, "m": 4, "s": 1}, {}),
    "s": ({"s": 1}, {}),
    "W": ({"kg": 1, "m": 2, "s": -3}, {}),
    "J": ({"kg": 1, "m": 2, "s": -2}, {"kJ": (1e-3, 0.0)}),
    "W/(m2.K)": ({"kg": 1, "s": -3, "K": -1}, {}),
}
