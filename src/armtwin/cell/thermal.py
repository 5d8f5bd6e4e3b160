"""The charge cooling from the oven to the closed press: a lumped energy balance with convection and radiation.

    m c dT/dt = -(h_conv(v, T) A (T - T_air) + h_mould A_bottom (T - T_mould) + ε σ A_rad (T⁴ - T_sur⁴))

- Forced convection on a flat plate in parallel flow at the charge's speed through still air, averaged over its
  length: laminar Nu = 0.664 Re^½ Pr^⅓, mixed laminar/turbulent Nu = (0.037 Re^⅘ - 871) Pr^⅓ above
  Re = 5·10⁵ (Incropera, Fundamentals of Heat and Mass Transfer, eqs. 7.30 and 7.38).
- Free convection: the hot upper face 0.54 Ra^¼ (10⁴..10⁷) and 0.15 Ra^⅓ (10⁷..10¹¹), the hot lower face
  0.27 Ra^¼, with L = A/P (eqs. 9.30-9.32); the vertical sides by Churchill and Chu (eq. 9.26).
- Mixed convection: Nu³ = Nu_forced³ + Nu_free³ (eq. 9.64).
- Air at 1 atm at the film temperature, from Incropera's Table A.4.
- Radiation of a grey body to large surroundings: q = ε σ A (T⁴ - T_sur⁴).

T is the charge's mean temperature. With Biot numbers well above 0.1 (a molten polymer conducts poorly) the skin
is colder than the mean: `surface_temperature` gives the skin of a semi-infinite solid under the mean heat
transfer coefficient of the same history (Incropera eq. 5.60), the figure the press-close limit is judged on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from armtwin.errors import InputError

SIGMA = 5.670374419e-8  # W/(m² K⁴), Stefan-Boltzmann constant (CODATA 2018)
GRAVITY = 9.80665  # m/s²
KELVIN = 273.15
RE_TRANSITION = 5e5  # flat plate, Incropera §7.2

#: Air at 1 atm (Incropera, Table A.4): T K, kinematic viscosity ν m²/s, conductivity k W/(m K), Prandtl number.
AIR_T_K = np.array([250.0, 300.0, 350.0, 400.0, 450.0, 500.0, 550.0, 600.0, 650.0, 700.0])
AIR_NU = np.array([11.44, 15.89, 20.92, 26.41, 32.39, 38.79, 45.57, 52.69, 60.21, 68.10]) * 1e-6
AIR_K = np.array([22.3, 26.3, 30.0, 33.8, 37.3, 40.7, 43.9, 46.9, 49.7, 52.4]) * 1e-3
AIR_PR = np.array([0.720, 0.707, 0.700, 0.690, 0.686, 0.684, 0.683, 0.685, 0.690, 0.695])


@dataclass(frozen=True)
class ThermalModel:
    """The charge as a box (length along its travel × width × height, m) and its surroundings; every value
    is an assumption stated in the cell file's [thermal] table."""

    mass_kg: float
    length_m: float
    width_m: float
    height_m: float
    specific_heat_J_kgK: float
    conductivity_W_mK: float
    emissivity: float
    oven_temperature_C: float
    air_temperature_C: float
    mould_temperature_C: float
    mould_contact_W_m2K: float
    min_close_temperature_C: float

    @property
    def area_m2(self) -> float:
        L, W, H = self.length_m, self.width_m, self.height_m
        return 2.0 * (L * W + L * H + W * H)

    @property
    def face_m2(self) -> float:
        """The upper (or lower) face."""
        return self.length_m * self.width_m

    @property
    def sides_m2(self) -> float:
        return 2.0 * (self.length_m + self.width_m) * self.height_m

    @property
    def density_kg_m3(self) -> float:
        return self.mass_kg / (self.length_m * self.width_m * self.height_m)

    @property
    def diffusivity_m2_s(self) -> float:
        """α = k / (ρ c)."""
        return self.conductivity_W_mK / (self.density_kg_m3 * self.specific_heat_J_kgK)

    def biot(self, h_W_m2K: float) -> float:
        """Bi = h L_c / k with L_c = V / A; the lumped model holds for the mean, the skin is colder when Bi > 0.1."""
        volume = self.length_m * self.width_m * self.height_m
        return h_W_m2K * volume / self.area_m2 / self.conductivity_W_mK


#: [thermal] keys of the cell file, the model's fields, and what each must be.
THERMAL_KEYS = {
    "length_mm": ("length_m", 1e-3), "width_mm": ("width_m", 1e-3), "height_mm": ("height_m", 1e-3),
    "specific_heat_J_kgK": ("specific_heat_J_kgK", 1.0), "conductivity_W_mK": ("conductivity_W_mK", 1.0),
    "emissivity": ("emissivity", 1.0), "oven_temperature_C": ("oven_temperature_C", 1.0),
    "air_temperature_C": ("air_temperature_C", 1.0), "mould_temperature_C": ("mould_temperature_C", 1.0),
    "mould_contact_W_m2K": ("mould_contact_W_m2K", 1.0), "min_close_temperature_C": ("min_close_temperature_C", 1.0),
}


def parse_thermal(f, table: dict, mass_kg: float) -> ThermalModel:
    """The [thermal] table of a cell file (`f` is model.loader.Fields, which names the field in every error)."""
    values = {}
    for key, (name, scale) in THERMAL_KEYS.items():
        positive = not key.endswith("_C")
        values[name] = f.number(table, f"thermal.{key}", positive=positive) * scale
    if values["emissivity"] > 1.0:
        f.fail("thermal.emissivity", f"expected a number in (0, 1], got {values['emissivity']}")
    for key in ("oven_temperature_C", "air_temperature_C", "mould_temperature_C", "min_close_temperature_C"):
        if not -50.0 <= values[key] <= 700.0:
            f.fail(f"thermal.{key}", f"expected -50..700 °C (the air table's range), got {values[key]}")
    if values["oven_temperature_C"] <= values["air_temperature_C"]:
        f.fail("thermal.oven_temperature_C", "expected the oven hotter than the air")
    if mass_kg <= 0:
        f.fail("charge.mass_kg", "a thermal model needs a charge mass > 0")
    model = ThermalModel(mass_kg=mass_kg, **values)
    if not 200.0 <= model.density_kg_m3 <= 5000.0:
        f.fail("thermal", f"charge.mass_kg over length × width × height gives {model.density_kg_m3:.0f} kg/m³; "
                          "expected 200..5000 (check the dimensions, mm)")
    return model


def air_properties(T_film_K):
    """(ν m²/s, k W/(m K), Pr) of air at 1 atm, interpolated in Incropera's Table A.4."""
    T = np.asarray(T_film_K, dtype=float)
    if np.any(T < AIR_T_K[0]) or np.any(T > AIR_T_K[-1]):
        raise InputError(f"film temperature outside Table A.4's {AIR_T_K[0]:.0f}..{AIR_T_K[-1]:.0f} K")
    return np.interp(T, AIR_T_K, AIR_NU), np.interp(T, AIR_T_K, AIR_K), np.interp(T, AIR_T_K, AIR_PR)


def nusselt_flat_plate(Re, Pr):
    """Average Nu over a flat plate in parallel flow: laminar (eq. 7.30), mixed above Re = 5·10⁵ (eq. 7.38)."""
    Re = np.asarray(Re, dtype=float)
    laminar = 0.664 * np.sqrt(Re) * np.cbrt(Pr)
    mixed = (0.037 * Re ** 0.8 - 871.0) * np.cbrt(Pr)
    return np.where(Re <= RE_TRANSITION, laminar, mixed)


def nusselt_upper_hot(Ra):
    """Upper face of a hot horizontal plate (eqs. 9.30, 9.31)."""
    Ra = np.asarray(Ra, dtype=float)
    return np.where(Ra <= 1e7, 0.54 * Ra ** 0.25, 0.15 * np.cbrt(Ra))


def nusselt_lower_hot(Ra):
    """Lower face of a hot horizontal plate (eq. 9.32)."""
    return 0.27 * np.asarray(Ra, dtype=float) ** 0.25


def nusselt_vertical(Ra, Pr):
    """Vertical plate over the whole range of Ra, Churchill and Chu (eq. 9.26)."""
    Ra = np.asarray(Ra, dtype=float)
    return (0.825 + 0.387 * Ra ** (1 / 6) / (1 + (0.492 / Pr) ** (9 / 16)) ** (8 / 27)) ** 2


def rayleigh(T_K, T_air_K, L_m, nu, Pr):
    """Ra_L = g β ΔT L³ / (ν α), β = 1 / T_film (ideal gas), α = ν / Pr."""
    T_film = 0.5 * (T_K + T_air_K)
    return GRAVITY * np.abs(T_K - T_air_K) / T_film * L_m ** 3 * Pr / nu ** 2


def mixed(Nu_forced, Nu_free):
    """Nu³ = Nu_F³ + Nu_N³ (eq. 9.64)."""
    return np.cbrt(Nu_forced ** 3 + Nu_free ** 3)


def convection_coefficients(model: ThermalModel, T_K, speed_m_s):
    """h (W/(m² K)) of the upper face, the lower face and the sides at charge temperature T and speed v."""
    T_air = model.air_temperature_C + KELVIN
    nu, k, Pr = air_properties(0.5 * (np.asarray(T_K, dtype=float) + T_air))
    L = model.length_m
    Nu_forced = nusselt_flat_plate(np.asarray(speed_m_s, dtype=float) * L / nu, Pr)
    L_face = model.face_m2 / (2.0 * (model.length_m + model.width_m))
    Ra_face = rayleigh(T_K, T_air, L_face, nu, Pr)
    Ra_side = rayleigh(T_K, T_air, model.height_m, nu, Pr)
    h_forced = Nu_forced * k / L
    h_upper = mixed(h_forced, nusselt_upper_hot(Ra_face) * k / L_face)
    h_lower = mixed(h_forced, nusselt_lower_hot(Ra_face) * k / L_face)
    h_sides = mixed(h_forced, nusselt_vertical(Ra_side, Pr) * k / model.height_m)
    return h_upper, h_lower, h_sides


def radiation_coefficient(model: ThermalModel, T_K):
    """h_r = ε σ (T + T_sur)(T² + T_sur²), so that q = h_r A (T - T_sur) (Incropera eq. 1.9)."""
    T_sur = model.air_temperature_C + KELVIN
    return model.emissivity * SIGMA * (T_K + T_sur) * (T_K ** 2 + T_sur ** 2)


@dataclass(frozen=True)
class Exposure:
    """What the charge goes through: at times t (s, from the grip) its speed (m/s, interpolated between samples)
    and whether it lies in the open mould (its lower face on the mould) instead of in the gripper (every face in
    air); in_mould[i] holds from t[i] to t[i + 1]."""

    t_s: np.ndarray
    speed_m_s: np.ndarray
    in_mould: np.ndarray


@dataclass(frozen=True)
class Cooling:
    """The mean temperature along the exposure, the heat transfer coefficients seen and the skin at the end."""

    t_s: np.ndarray
    temperature_C: np.ndarray
    h_air_W_m2K: np.ndarray
    surface_temperature_C: np.ndarray

    @property
    def final_C(self) -> float:
        return float(self.temperature_C[-1])

    @property
    def final_surface_C(self) -> float:
        return float(self.surface_temperature_C[-1])


def _heat_loss_W(model: ThermalModel, T_K, speed, in_mould):
    """The right-hand side's heat flow out of the charge, W, and the area-averaged air-side h (convection +
    radiation) of the upper face."""
    T_air = model.air_temperature_C + KELVIN
    h_up, h_low, h_side = convection_coefficients(model, T_K, speed)
    h_rad = radiation_coefficient(model, T_K)
    A_face, A_sides = model.face_m2, model.sides_m2
    air = (h_up + h_rad) * A_face + (h_side + h_rad) * A_sides
    if in_mould:
        mould = model.mould_contact_W_m2K * A_face * (T_K - (model.mould_temperature_C + KELVIN))
    else:
        air = air + (h_low + h_rad) * A_face
        mould = 0.0
    return air * (T_K - T_air) + mould, h_up + h_rad


def cool(model: ThermalModel, exposure: Exposure, dt: float = 0.05) -> Cooling:
    """Integrate the energy balance from the oven temperature with RK4 on a grid of `dt` seconds."""
    t_end = float(exposure.t_s[-1])
    n = max(int(np.ceil(t_end / dt)), 1)
    t = np.linspace(0.0, t_end, n + 1)
    h = t_end / n
    speed = lambda s: float(np.interp(s, exposure.t_s, exposure.speed_m_s))  # noqa: E731
    mould = lambda s: bool(exposure.in_mould[min(np.searchsorted(exposure.t_s, s, side="right") - 1,  # noqa: E731
                                                  len(exposure.t_s) - 1)])
    C = model.mass_kg * model.specific_heat_J_kgK
    T = np.empty(n + 1)
    h_air = np.empty(n + 1)
    T[0] = model.oven_temperature_C + KELVIN
    for i in range(n):
        s, in_mould = t[i], mould(t[i] + 0.5 * h)
        f = lambda tau, x: -_heat_loss_W(model, x, speed(tau), in_mould)[0] / C  # noqa: E731
        k1 = f(s, T[i])
        k2 = f(s + h / 2, T[i] + h / 2 * k1)
        k3 = f(s + h / 2, T[i] + h / 2 * k2)
        k4 = f(s + h, T[i] + h * k3)
        T[i + 1] = T[i] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        h_air[i] = _heat_loss_W(model, T[i], speed(s), in_mould)[1]
    h_air[n] = _heat_loss_W(model, T[n], speed(t_end), mould(t_end))[1]
    return Cooling(t, T - KELVIN, h_air, surface_temperature(model, t, h_air) - KELVIN)


def surface_temperature(model: ThermalModel, t_s, h_W_m2K):
    """Skin temperature (K) of a semi-infinite solid, initially at the oven temperature, under convection to the
    air with the running mean of h: (T_s - T_i)/(T_∞ - T_i) = 1 - exp(β²) erfc(β), β = h √(α t) / k
    (Incropera eq. 5.60 at x = 0). scipy.special is imported here, not with the module: loading a cell file
    needs none of it."""
    from scipy.special import erfcx

    t = np.asarray(t_s, dtype=float)
    h = np.asarray(h_W_m2K, dtype=float)
    dt = np.diff(t, prepend=t[0])
    h_mean = np.where(t > 0, np.cumsum(h * dt) / np.where(t > 0, t, 1.0), h)
    beta = h_mean * np.sqrt(model.diffusivity_m2_s * t) / model.conductivity_W_mK
    T_i = model.oven_temperature_C + KELVIN
    T_air = model.air_temperature_C + KELVIN
    return T_i + (T_air - T_i) * (1.0 - erfcx(beta))


def time_budget(model: ThermalModel, exposure: Exposure, horizon_s: float = 3600.0) -> float | None:
    """The longest time from the grip to the press closing for which the skin still meets the minimum
    press-close temperature: the exposure continued with the charge lying in the mould (s), by bisection; 0 when
    the skin is below it at once, None when it still meets it after `horizon_s`."""
    def skin_at(t_close: float) -> float:
        if t_close <= exposure.t_s[-1]:
            keep = exposure.t_s <= t_close
            ext = Exposure(np.append(exposure.t_s[keep], t_close), np.append(exposure.speed_m_s[keep], 0.0),
                           np.append(exposure.in_mould[keep], exposure.in_mould[keep][-1]))
        else:
            ext = Exposure(np.append(exposure.t_s, t_close), np.append(exposure.speed_m_s, 0.0),
                           np.append(exposure.in_mould, True))
        return cool(model, ext, dt=max(t_close / 400.0, 0.02)).final_surface_C

    lo, hi = 1e-3, horizon_s
    if skin_at(lo) < model.min_close_temperature_C:
        return 0.0
    if skin_at(hi) >= model.min_close_temperature_C:
        return None
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if skin_at(mid) >= model.min_close_temperature_C else (lo, mid)
        if hi - lo < 0.01:
            break
    return lo
