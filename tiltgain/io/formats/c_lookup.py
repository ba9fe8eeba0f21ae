"""The C code of the look-up: the float's bits, its class (finite, NaN, ±inf), the
interpolation from the nearer breakpoint, and one ``p_<gain>_at(speed_kmh)`` per gain table.

Emitted as lines of C by :mod:`.c_header` into both of its forms (the header-only
``schedule.h`` and the ``schedule_cal.c`` of the calibration pair); the arithmetic and the fault
policy are described there.
"""

from __future__ import annotations

from ...design.sweep import Schedule

__all__ = ["GAIN_ARRAYS", "lookup_functions", "bit_cast_probe"]

GAIN_ARRAYS = (("k_dtheta", "K_dtheta", "rad/rad", "steering gain K_dtheta"),
               ("k_delta_d", "K_delta_d", "rad/(m/s^2)", "steer demand gain K_delta_d"),
               ("k_theta_d", "K_theta_d", "rad/(m/s^2)", "tilt demand gain K_theta_d"))
"""(C name after the prefix, row attribute, unit, meaning) of each gain table."""


def lookup_functions(schedule: Schedule, p: str, static: str, public: str, table_qualifier: str,
               ) -> list[str]:
    """The look-up functions: ``static`` qualifies the helpers, ``public`` the interface
    (``static inline`` both in the header-only form; ``static`` and nothing in the pair)."""
    P = p.upper()
    pre = f"{public} " if public else ""
    out = [
        "/* The bits of a float: through a union in C (C99 6.5.2.3, a documented deviation from",
        " * MISRA C:2012 rule 19.2), with __builtin_bit_cast in C++ where the compiler has it. */",
        f"{static} uint32_t {p}bits_({p}float32_t x)",
        "{",
        f"#if defined(__cplusplus) && defined({P}HAVE_BIT_CAST_)",
        "    return __builtin_bit_cast(uint32_t, x);",
        "#else",
        f"    union {{ {p}float32_t f; uint32_t u; }} pun;",
        "    pun.f = x;",
        "    return pun.u;",
        "#endif",
        "}",
        "",
        f"/* {P}FINITE_, {P}NAN_, {P}POS_INF_ or {P}NEG_INF_, from the bits. */",
        f"{static} int32_t {p}class_({p}float32_t speed_kmh)",
        "{",
        f"    uint32_t bits = {p}bits_(speed_kmh);",
        f"    int32_t result = {P}FINITE_;",
        f"    if ((bits & {P}F32_EXPONENT_) == {P}F32_EXPONENT_) {{",
        f"        if ((bits & {P}F32_FRACTION_) != 0U) {{",
        f"            result = {P}NAN_;",
        f"        }} else if ((bits & {P}F32_SIGN_) != 0U) {{",
        f"            result = {P}NEG_INF_;",
        "        } else {",
        f"            result = {P}POS_INF_;",
        "        }",
        "    }",
        "    return result;",
        "}",
        "",
    ]
    if len(schedule.rows) == 1:
        out += [
            "/* One row: every look-up gives it. */",
            f"{static} {p}float32_t {p}interp_({table_qualifier} {p}float32_t table[],",
            f"    {p}float32_t speed_kmh)",
            "{",
            "    (void)speed_kmh;",
            "    return table[0];",
            "}",
            "",
            f"/* The worst {P}STATUS_* of the rows a look-up at speed_kmh uses. */",
            f"{pre}uint8_t {p}status_at({p}float32_t speed_kmh)",
            "{",
            "    (void)speed_kmh;",
            f"    return {p}status[0];",
            "}",
            "",
        ]
    else:
        out += [
            "/* The segment [v[i], v[i + 1]] a look-up uses (0 <= i <= N - 2), the weight w of",
            " * the far breakpoint measured from the nearer one (0 <= w <= 1/2) and which is",
            " * nearer (*upper: v[i + 1]); w = 0 at a breakpoint and outside the table. */",
            f"{static} int32_t {p}segment_({p}float32_t speed_kmh, {p}float32_t *weight, "
            "bool *upper)",
            "{",
            "    int32_t i = 0;",
            f"    int32_t speed_class = {p}class_(speed_kmh);",
            "    *weight = 0.0f;",
            "    *upper = false;",
            f"    if (speed_class == {P}NAN_) {{",
            f"        if (({P}NAN_ROW) == ({P}N - 1)) {{",
            f"            i = {P}N - 2;",
            "            *upper = true;",
            "        } else {",
            f"            i = {P}NAN_ROW;",
            "        }",
            f"    }} else if (speed_class == {P}POS_INF_) {{",
            f"        i = {P}N - 2;",
            "        *upper = true;",
            f"    }} else if (speed_class == {P}NEG_INF_) {{",
            "        i = 0;",
            f"    }} else if (speed_kmh <= {p}speed_kmh[0]) {{",
            "        i = 0;",
            f"    }} else if (speed_kmh >= {p}speed_kmh[{P}N - 1]) {{",
            f"        i = {P}N - 2;",
            "        *upper = true;",
            "    } else {",
            f"        {p}float32_t below;",
            f"        {p}float32_t above;",
            f"        for (i = 0; i < ({P}N - 2); ++i) {{",
            f"            if (speed_kmh < {p}speed_kmh[i + 1]) {{",
            "                break;",
            "            }",
            "        }",
            f"        below = speed_kmh - {p}speed_kmh[i];",
            f"        above = {p}speed_kmh[i + 1] - speed_kmh;",
            "        if (below <= above) {",
            f"            *weight = below * {p}inv_dspeed_kmh[i];",
            "        } else {",
            f"            *weight = above * {p}inv_dspeed_kmh[i];",
            "            *upper = true;",
            "        }",
            "    }",
            "    return i;",
            "}",
            "",
            "/* table[] interpolated at speed_kmh, from the nearer breakpoint. */",
            f"{static} {p}float32_t {p}interp_({table_qualifier} {p}float32_t table[],",
            f"    {p}float32_t speed_kmh)",
            "{",
            f"    {p}float32_t weight;",
            "    bool upper;",
            f"    int32_t i = {p}segment_(speed_kmh, &weight, &upper);",
            f"    {p}float32_t a = table[i];",
            f"    {p}float32_t b = table[i + 1];",
            f"    {p}float32_t result;",
            "    if (weight <= 0.0f) {",
            "        if (upper) {",
            "            result = b;",
            "        } else {",
            "            result = a;",
            "        }",
            "    } else if (upper) {",
            "        result = b - ((b - a) * weight);",
            "    } else {",
            "        result = a + ((b - a) * weight);",
            "    }",
            "    return result;",
            "}",
            "",
            f"/* The worst {P}STATUS_* of the rows a look-up at speed_kmh uses. */",
            f"{pre}uint8_t {p}status_at({p}float32_t speed_kmh)",
            "{",
            f"    {p}float32_t weight;",
            "    bool upper;",
            f"    int32_t i = {p}segment_(speed_kmh, &weight, &upper);",
            f"    uint8_t first = {p}status[i];",
            f"    uint8_t second = {p}status[i + 1];",
            "    uint8_t result;",
            "    if (weight > 0.0f) {",
            "        if (second > first) {",
            "            result = second;",
            "        } else {",
            "            result = first;",
            "        }",
            "    } else if (upper) {",
            "        result = second;",
            "    } else {",
            "        result = first;",
            "    }",
            "    return result;",
            "}",
            "",
        ]
    out += [
        "/* true when speed_kmh is a finite number, false for NaN and +-inf. */",
        f"{pre}bool {p}speed_is_finite({p}float32_t speed_kmh)",
        "{",
        f"    return {p}class_(speed_kmh) == {P}FINITE_;",
        "}",
        "",
    ]
    for name, _, unit, what in GAIN_ARRAYS:
        out += [f"/* {what} [{unit}] at speed_kmh [km/h]. */",
                f"{pre}{p}float32_t {p}{name}_at({p}float32_t speed_kmh)",
                "{",
                f"    return {p}interp_({p}{name}, speed_kmh);",
                "}",
                ""]
    return out


def bit_cast_probe(P: str) -> list[str]:
    """``P_HAVE_BIT_CAST_`` where a C++ compiler has ``__builtin_bit_cast``."""
    return ["/* C++: __builtin_bit_cast where the compiler has it (GCC 11, Clang 9). */",
            "#if defined(__cplusplus) && defined(__has_builtin)",
            "#if __has_builtin(__builtin_bit_cast)",
            f"#define {P}HAVE_BIT_CAST_ 1",
            "#endif",
            "#endif",
            ""]
