"""An independent, scalar, pure-Python transcription of the slide formulas ("II.2 Illumination Models").

Written term by term from the formulas, using only ``math``; it does not import phonglab. Lights and materials
are plain dicts so the tests can build both this reference's inputs and the package's objects from one
random draw.

Per light and colour channel:  R_a·I_a + R_d·(n·d)·I_d + R_s·(r·v)^σ·I_s,  with I_* the intensity arriving at p
(directional: L; point: L / (k_c + k_l‖p−l‖ + k_q‖p−l‖²); spot: the point value times (s·(p−l)/‖p−l‖)^τ, and 0
outside the cone), d the unit vector from p to the light, r the reflection of d about n, v the unit vector from
p to the viewer; diffuse and specular are 0 where n·d ≤ 0. Plus global ambient × R_a and emission E.
"""

import math


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def scale(a, s):
    return [a[0] * s, a[1] * s, a[2] * s]


def length(a):
    return math.sqrt(dot(a, a))


def unit(a):
    return scale(a, 1.0 / length(a))


def intensity_factor(light, p):
    """The factor by which the light's L is scaled on its way to p, and d (unit, from p to the light)."""
    if light["type"] == "directional":
        return 1.0, unit(scale(light["direction"], -1.0))
    position = light["position"]
    distance = length(sub(p, position))
    k_c, k_l, k_q = light["attenuation"]
    factor = 1.0 / (k_c + k_l * distance + k_q * distance * distance)
    d = unit(sub(position, p))
    if light["type"] == "spot" and light["cutoff"] != 180.0:
        s = unit(light["direction"])
        cosine = dot(s, unit(sub(p, position)))
        if cosine < math.cos(math.radians(light["cutoff"])):
            return 0.0, d
        factor *= cosine ** light["exponent"]
    return factor, d


def shade_sample(p, n, eye, lights, material, global_ambient=(0.0, 0.0, 0.0)):
    """Colour [r, g, b] at point p with normal n (any length) seen from eye, per the slides."""
    n = unit(n)
    v = unit(sub(eye, p))
    colour = []
    for c in range(3):
        total = material["emission"][c] + global_ambient[c] * material["ambient"][c]
        for light in lights:
            if light["type"] == "ambient":
                total += material["ambient"][c] * light["colour"][c]
                continue
            factor, d = intensity_factor(light, p)
            i_a = light["ambient"][c] * factor
            i_d = light["diffuse"][c] * factor
            i_s = light["specular"][c] * factor
            total += material["ambient"][c] * i_a
            n_dot_d = dot(n, d)
            if n_dot_d > 0.0:
                r = sub(scale(n, 2.0 * n_dot_d), d)
                r_dot_v = max(dot(r, v), 0.0)
                total += material["diffuse"][c] * n_dot_d * i_d
                total += material["specular"][c] * r_dot_v ** material["shininess"] * i_s
        colour.append(total)
    return colour
