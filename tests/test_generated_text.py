"""The committed generated files read well: named C locals with a legend, and a correct equations document."""

from __future__ import annotations

import re

from modelgen.generated import DEFAULT_OUT, DEFAULT_SPEC, runtime_values

C_FILE = DEFAULT_OUT / "paper_vehicle_model.c"
DOC = DEFAULT_OUT / "paper_vehicle.md"


def test_every_appendix_a_force_can_be_found_by_name_in_the_c():
    text = C_FILE.read_text()
    for name in ("F_xfL1", "F_yfR4", "F_zfL2", "F_ytR1", "F_yhxL2", "F_sxR1", "F_yzd2", "N_L3", "xi_xR2", "eps_L1"):
        assert re.search(rf"\bconst double {name} = |/\* {name} \*/", text), name
    assert not re.search(r"const double v\d+ =", text)  # no anonymous locals for named intermediates


def test_the_c_header_maps_every_state_and_parameter():
    text = C_FILE.read_text()
    head = text[: text.index('#include "rt_model.h"')]
    info = runtime_values(DEFAULT_SPEC)["parameters"]
    for j, p in enumerate(info):
        assert f" *   p[{j}] {p['name']} [{p['unit']}]" in head, p["name"]
    assert " *   x[0] y_w1 [m]" in head and " *   x[61] y_sxR2 [m]" in head and " *   x[28] dpsi_w1 [rad/s]" in head
    assert "2:bump_stop" in head


def test_jacobian_and_outputs_are_labelled():
    text = C_FILE.read_text()
    assert "/* J[0*62+27]: d(rate of y_w1)/d(dy_w1) */" in text
    assert re.search(r"y\[\d+\] = [^;]+;  /\* YQ_L1 \*/", text)


def test_equations_document_prints_labels_and_runtime_functions():
    doc = DOC.read_text()
    assert "- (N/N_0)^(2/3), L: $$" in doc  # the label keeps its parenthesis
    assert "operatorname" not in doc and "SatEps" not in doc and "CbrtPos" not in doc
    assert r"\sqrt[3]{\frac{N_{L1}}{N_{0}}}" in doc and r"\varepsilon_{\mathrm{sat}}(" in doc
