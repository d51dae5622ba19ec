/* errors.py: messages that name the variable, its value, its unit and the rule. */
#include "airsusp_model.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Python's float repr: the shortest round-trip digits, fixed notation for 1e-4 <= |v| < 1e16. */
void airsusp_repr(double v, char *buf, size_t n) {
    char tmp[40], digits[24], out[64];
    int p, exp10, nd = 0, k = 0;
    if (isnan(v)) { snprintf(buf, n, "nan"); return; }
    if (isinf(v)) { snprintf(buf, n, v > 0 ? "inf" : "-inf"); return; }
    if (v == 0.0) { snprintf(buf, n, signbit(v) ? "-0.0" : "0.0"); return; }
    for (p = 1; p <= 17; p++) {
        snprintf(tmp, sizeof tmp, "%.*e", p - 1, v);
        if (strtod(tmp, NULL) == v) break;
    }
    {   /* tmp is [-]d[.ddd]e[+-]xx */
        const char *s = tmp;
        if (*s == '-') { out[k++] = '-'; s++; }
        for (; *s && *s != 'e'; s++)
            if (*s != '.') digits[nd++] = *s;
        digits[nd] = '\0';
        exp10 = atoi(s + 1);
    }
    if (exp10 >= -4 && exp10 < 16) {
        int i;
        if (exp10 < 0) {
            out[k++] = '0'; out[k++] = '.';
            for (i = 0; i < -exp10 - 1; i++) out[k++] = '0';
            for (i = 0; i < nd; i++) out[k++] = digits[i];
        } else {
            for (i = 0; i <= exp10; i++) out[k++] = i < nd ? digits[i] : '0';
            out[k++] = '.';
            if (nd > exp10 + 1)
                for (i = exp10 + 1; i < nd; i++) out[k++] = digits[i];
            else
                out[k++] = '0';
        }
        out[k] = '\0';
    } else {
        int i;
        out[k++] = digits[0];
        if (nd > 1) {
            out[k++] = '.';
            for (i = 1; i < nd; i++) out[k++] = digits[i];
        }
        snprintf(out + k, sizeof out - (size_t)k, "e%c%02d", exp10 < 0 ? '-' : '+', abs(exp10));
    }
    snprintf(buf, n, "%s", out);
}

void airsusp_format_number(double v, char *buf, size_t n) {
    char r[64];
    airsusp_repr(v, r, sizeof r);
    if (isfinite(v) && strlen(r) > 12)
        snprintf(buf, n, "%.12g", v);
    else
        snprintf(buf, n, "%s", r);
}

void airsusp_violation_text(char *buf, size_t n, const char *name, const char *value, const char *unit,
                            const char *rule) {
    int with_unit = unit && unit[0] && strcmp(unit, "1") != 0;
    snprintf(buf, n, "%s = %s%s%s violates the rule: %s", name, value, with_unit ? " " : "", with_unit ? unit : "",
             rule);
}

airsusp_code airsusp_fail(airsusp_error *err, airsusp_code code, const char *fmt, ...) {
    va_list ap;
    err->code = code;
    va_start(ap, fmt);
    vsnprintf(err->text, sizeof err->text, fmt, ap);
    va_end(ap);
    return code;
}

airsusp_code airsusp_input_violation(airsusp_error *err, const char *name, double value, const char *unit,
                                     const char *rule) {
    char num[64];
    airsusp_format_number(value, num, sizeof num);
    airsusp_violation_text(err->text, sizeof err->text, name, num, unit, rule);
    err->code = AIRSUSP_INPUT_ERROR;
    return AIRSUSP_INPUT_ERROR;
}
