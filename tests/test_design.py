"""Orthogonal arrays (constructed over GF(p)), full factorials and design matrices."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import numpy as np
import pytest

from railsim.studies.design import (
    design_matrix,
    full_factorial,
    generator_pairs,
    is_orthogonal,
    orthogonal_array,
    parse_array_name,
)

# A few rows of the paper's Table 3 (1-based test number -> levels), so the check
# means something without ../shared/reference as well.
TABLE3_SAMPLE = {
    1: [1, 1, 1, 1, 1, 1],
    2: [1, 2, 3, 4, 5, 2],
    6: [2, 1, 5, 4, 3, 5],
    9: [2, 4, 1, 3, 5, 3],
    13: [3, 3, 3, 3, 3, 1],
    18: [4, 3, 2, 1, 5, 5],
    24: [5, 4, 3, 2, 1, 5],
    25: [5, 5, 5, 5, 5, 1],
}

# Taguchi's standard L9(3^4), i.e. the Bose construction a, b, b + a, b + 2a.
TAGUCHI_L9 = np.array(
    [
        [1, 1, 1, 1],
        [1, 2, 2, 2],
        [1, 3, 3, 3],
        [2, 1, 2, 3],
        [2, 2, 3, 1],
        [2, 3, 1, 2],
        [3, 1, 3, 2],
        [3, 2, 1, 3],
        [3, 3, 2, 1],
    ]
)


def parse_table3(paper: Path) -> np.ndarray:
    """The 25 rows of integers that follow the '**Table 3**' line of paper.md."""
    lines = paper.read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.lstrip().startswith("**Table 3**"))
    rows = []
    for line in lines[start + 1 :]:
        if line.lstrip().startswith("**Table") or len(rows) == 25:
            break
        tokens = re.split(r"[\s|]+", line.strip().strip("|"))
        if len(tokens) == 7 and all(t.isdigit() for t in tokens):
            rows.append([int(t) for t in tokens])
    assert len(rows) == 25, f"parsed {len(rows)} rows of Table 3"
    table = np.array(rows)
    assert np.array_equal(table[:, 0], np.arange(1, 26)), "test numbers 1 … 25"
    return table[:, 1:]


def pair_counts(arr: np.ndarray, i: int, j: int, p: int) -> np.ndarray:
    counts = np.zeros((p, p), dtype=int)
    np.add.at(counts, (arr[:, i] - 1, arr[:, j] - 1), 1)
    return counts


# --------------------------------------------------------------------------- L25


def test_l25_matches_table3_of_paper(reference_dir):
    table = parse_table3(reference_dir / "paper.md")
    assert table.shape == (25, 6)
    np.testing.assert_array_equal(orthogonal_array("L25"), table)


def test_l25_literal_rows_shape_levels():
    oa = orthogonal_array("L25")
    assert oa.shape == (25, 6)
    assert np.issubdtype(oa.dtype, np.integer)
    assert set(np.unique(oa)) == {1, 2, 3, 4, 5}
    for test, row in TABLE3_SAMPLE.items():
        assert oa[test - 1].tolist() == row, f"Table 3 test {test}"
    # a is the slow index: factor 1 is 1,1,1,1,1,2,…; factor 2 cycles 1…5.
    assert oa[:, 0].tolist() == [lvl for lvl in range(1, 6) for _ in range(5)]
    assert oa[:, 1].tolist() == list(range(1, 6)) * 5


def test_paper_generator_pairs():
    assert generator_pairs(5) == [(1, 0), (0, 1), (4, 2), (3, 3), (2, 4), (4, 1)]
    # The rule: (1 - t, t) for t = 0 … p-1, then (-1, 1).
    for p in (2, 3, 7, 11):
        pairs = generator_pairs(p)
        assert pairs[:p] == [((1 - t) % p, t) for t in range(p)]
        assert pairs[p] == (p - 1, 1)


@pytest.mark.parametrize("name", ["L25", "L25(5^6)", "l25", "L_25", "L_{25}", " L25 ( 5^6 ) ", "L25(5^{6})"])
def test_name_variants(name):
    np.testing.assert_array_equal(orthogonal_array(name), orthogonal_array("L25"))


# ------------------------------------------------------------------ orthogonality


@pytest.mark.parametrize("p", [2, 3, 5, 7, 11, 13])
@pytest.mark.parametrize("construction", ["paper", "bose"])
def test_every_level_pair_exactly_once(p, construction):
    oa = orthogonal_array(f"L{p * p}", construction=construction)
    assert oa.shape == (p * p, p + 1)
    assert set(np.unique(oa)) == set(range(1, p + 1))
    assert oa[0].tolist() == [1] * (p + 1)
    for i, j in itertools.combinations(range(p + 1), 2):
        assert np.all(pair_counts(oa, i, j, p) == 1), (p, i, j)
    assert is_orthogonal(oa)
    assert is_orthogonal(oa, strength=1)
    if p > 2:
        # Not strength 3 (p² runs cannot hold p³ triples).
        assert not is_orthogonal(oa, strength=3)


def test_l9_l49_names():
    assert orthogonal_array("L9").shape == (9, 4)
    assert orthogonal_array("L9(3^4)").shape == (9, 4)
    assert orthogonal_array("L49").shape == (49, 8)
    assert orthogonal_array("L121").shape == (121, 12)
    assert orthogonal_array("L169(13^14)").shape == (169, 14)


def test_bose_l9_is_taguchi_standard():
    np.testing.assert_array_equal(orthogonal_array("L9", construction="bose"), TAGUCHI_L9)
    assert generator_pairs(5, "bose") == [(1, 0), (0, 1), (1, 1), (2, 1), (3, 1), (4, 1)]


def test_is_orthogonal_false_for_perturbed():
    oa = orthogonal_array("L25")
    bad = oa.copy()
    bad[7, 3] = bad[7, 3] % 5 + 1  # change one level
    assert not is_orthogonal(bad)
    swapped = oa.copy()
    swapped[[0, 1], 2] = swapped[[1, 0], 2]  # swap two entries of one column: stays balanced
    assert is_orthogonal(swapped, strength=1)
    assert not is_orthogonal(swapped)
    dup = np.column_stack([oa, oa[:, 2]])  # a repeated column is not orthogonal to itself
    assert not is_orthogonal(dup)
    assert not is_orthogonal(oa[:-1])  # drop a run
    assert is_orthogonal(TAGUCHI_L9.tolist())


def test_is_orthogonal_argument_errors():
    with pytest.raises(ValueError, match="2-D"):
        is_orthogonal(np.arange(5))
    with pytest.raises(ValueError, match="strength"):
        is_orthogonal(orthogonal_array("L9"), strength=5)
    with pytest.raises(ValueError, match="strength"):
        is_orthogonal(orthogonal_array("L9"), strength=0)


# ------------------------------------------------------------------------ names


@pytest.mark.parametrize("name", ["L16", "L16(2^15)", "L8", "L27", "L1", "L36", "L12"])
def test_non_prime_or_non_square_rejected(name):
    with pytest.raises(ValueError, match="only .*prime p is supported") as exc:
        orthogonal_array(name)
    assert "Two-level arrays" in str(exc.value) and "not built" in str(exc.value)


def test_l16_message_says_4_not_prime():
    with pytest.raises(ValueError, match="16 = 4² but 4 is not prime"):
        orthogonal_array("L16")


@pytest.mark.parametrize("name", ["", "L", "X25", "L25x", "L25(5)", "25", "Lfoo", "L25(5^6"])
def test_malformed_names(name):
    with pytest.raises(ValueError, match="malformed orthogonal-array name"):
        orthogonal_array(name)


def test_inconsistent_parenthesis():
    with pytest.raises(ValueError, match=r"L25 is L25\(5\^6\), not L25\(5\^5\)"):
        orthogonal_array("L25(5^5)")
    with pytest.raises(ValueError, match="inconsistent"):
        orthogonal_array("L25(3^6)")
    assert parse_array_name("L49(7^8)") == 7


def test_unknown_construction():
    with pytest.raises(ValueError, match="unknown construction"):
        orthogonal_array("L25", construction="taguchi")


# ---------------------------------------------------------------- full factorial


def test_full_factorial_shape_and_order():
    ff = full_factorial([2, 3, 4])
    assert ff.shape == (24, 3)
    assert ff[0].tolist() == [1, 1, 1]
    assert ff[1].tolist() == [1, 1, 2]  # last factor fastest
    assert ff[4].tolist() == [1, 2, 1]
    assert ff[12].tolist() == [2, 1, 1]
    assert ff[-1].tolist() == [2, 3, 4]
    assert [tuple(r) for r in ff] == list(itertools.product(range(1, 3), range(1, 4), range(1, 5)))
    assert is_orthogonal(ff, strength=3)
    assert full_factorial([5]).tolist() == [[1], [2], [3], [4], [5]]


def test_full_factorial_errors():
    with pytest.raises(ValueError, match="at least one factor"):
        full_factorial([])
    with pytest.raises(ValueError, match="positive integers"):
        full_factorial([3, 0])
    with pytest.raises(ValueError, match="positive integers"):
        full_factorial([2.5])


# ----------------------------------------------------------------- design matrix


def test_design_matrix_orthogonal():
    dm = design_matrix("L25", 6, [5] * 6)
    np.testing.assert_array_equal(dm, orthogonal_array("L25"))
    dm4 = design_matrix("L25(5^6)", 4, [5, 5, 5, 5])
    np.testing.assert_array_equal(dm4, orthogonal_array("L25")[:, :4])
    assert is_orthogonal(dm4)
    np.testing.assert_array_equal(design_matrix("L9", 3, 3), orthogonal_array("L9")[:, :3])


def test_design_matrix_full():
    np.testing.assert_array_equal(design_matrix("full", 2, [3, 2]), full_factorial([3, 2]))
    np.testing.assert_array_equal(design_matrix("Full", 3, 2), full_factorial([2, 2, 2]))


def test_design_matrix_errors():
    with pytest.raises(ValueError, match="has only 6 columns .* but 7 factors"):
        design_matrix("L25", 7, [5] * 7)
    with pytest.raises(ValueError, match=r"needs exactly 5 levels per factor, but factor\(s\) \[2\] have \[3\]"):
        design_matrix("L25", 3, [5, 3, 5])
    with pytest.raises(ValueError, match="n_levels has 2 entries but n_factors is 3"):
        design_matrix("full", 3, [2, 2])
    with pytest.raises(ValueError, match="unknown design 'taguchi'"):
        design_matrix("taguchi", 2, [2, 2])
    with pytest.raises(ValueError, match="only .*prime p is supported"):
        design_matrix("L16", 3, [2, 2, 2])
    with pytest.raises(ValueError, match="n_factors must be a positive integer"):
        design_matrix("full", 0, [])
