"""Clustering of distance matrices, tree outputs, and the labels files."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.io.labels import match_labels, read_labels, write_labels
from mocapgeo.library import cluster as cl


def blobs(sizes=(5, 4, 3), spread=0.3, gap=10.0, seed=0):
    """(N, N) Euclidean distances of well separated 3-d blobs, their names and labels."""
    rng = np.random.default_rng(seed)
    pts, labels = [], []
    for b, size in enumerate(sizes):
        centre = np.zeros(3)
        centre[b % 3] = gap * (1 + b // 3)
        pts.append(centre + spread * rng.normal(size=(size, 3)))
        labels += [f"class{b}"] * size
    X = np.concatenate(pts)
    D = np.linalg.norm(X[:, None] - X[None], axis=-1)
    names = [f"m{i:02d}" for i in range(len(X))]
    return D, names, labels


def parse_newick(text):
    """Minimal Newick reader for the tests: {leaf: distance from the root}."""
    assert text.endswith(";")
    pos = 0
    depth: dict[str, float] = {}

    def node(acc):
        nonlocal pos
        if text[pos] == "(":
            pos += 1
            children = []
            while True:
                children.append(node_with_length())
                if text[pos] == ",":
                    pos += 1
                    continue
                assert text[pos] == ")"
                pos += 1
                return children
        m = re.compile(r"'(?:[^']|'')*'|[^:,();]+").match(text, pos)
        pos = m.end()
        name = m.group(0)
        return name[1:-1].replace("''", "'") if name.startswith("'") else name

    def node_with_length():
        nonlocal pos
        sub = node(None)
        assert text[pos] == ":"
        m = re.compile(r"[0-9.eE+-]+").match(text, pos + 1)
        pos = m.end()
        return sub, float(m.group(0))

    def walk(sub, acc):
        if isinstance(sub, str):
            depth[sub] = acc
        else:
            for child, length in sub:
                walk(child, acc + length)

    walk(node(None), 0.0)
    assert text[pos] == ";"
    return depth


@pytest.mark.parametrize("method", cl.METHODS)
def test_separated_blobs_are_found_by_every_method(method):
    D, names, labels = blobs()
    c = cl.cluster_matrix(D, names, method, k=3, labels=labels)
    assert c.scores == {"ari": 1.0, "nmi": pytest.approx(1.0), "purity": 1.0, "nn1": 1.0}
    assert c.clusters.tolist() == [1] * 5 + [2] * 4 + [3] * 3
    assert 0.0 < c.cophenetic <= 1.0
    # the cut rules agree: by labels, by widest gap, by a threshold between the levels
    assert cl.cluster_matrix(D, names, method, labels=labels).clusters.tolist() == \
        c.clusters.tolist()
    assert cl.widest_gap_k(c.Z) == 3
    heights = c.Z[:, 2]
    t = (heights[-3] + heights[-2]) / 2
    assert cl.cut(c.Z, threshold=t).tolist() == c.clusters.tolist()


def test_ultrametric_matrix_has_cophenetic_correlation_one():
    # distances that already are a tree: 2 pairs merging at 1, joined at 3
    D = np.array([[0, 1, 3, 3], [1, 0, 3, 3], [3, 3, 0, 1], [3, 3, 1, 0]], dtype=float)
    for method in ("average", "complete", "single"):
        Z = cl.linkage(D, method)
        assert cl.cophenetic_correlation(Z, D) == pytest.approx(1.0)
        assert Z[:, 2].tolist() == [1.0, 1.0, 3.0]


def test_tree_and_newick_agree_with_the_linkage():
    D, names, _ = blobs(sizes=(4, 3, 3), seed=3)
    Z = cl.linkage(D, "average")
    t = cl.tree(Z, names)
    assert t["height"] == pytest.approx(Z[-1, 2])
    assert t["size"] == len(names)

    def leaves(node):
        return [node["name"]] if "name" in node else [x for ch in node["children"]
                                                       for x in leaves(ch)]

    assert leaves(t) == [names[i] for i in cl.leaf_order(Z)]
    depth = parse_newick(cl.newick(Z, names))
    assert sorted(depth) == sorted(names)
    for d in depth.values():  # root-to-leaf length = root height for every leaf
        assert d == pytest.approx(Z[-1, 2], rel=1e-12)
    json.dumps(t, allow_nan=False)


def test_newick_quotes_awkward_names():
    D = np.array([[0, 1.0, 2.0], [1.0, 0, 2.0], [2.0, 2.0, 0]])
    names = ["walk (slow)", "it's", "plain"]
    text = cl.newick(cl.linkage(D), names)
    assert "'walk (slow)'" in text and "'it''s'" in text
    assert sorted(parse_newick(text)) == sorted(names)


def test_cut_by_k_with_tied_heights_gives_exactly_k():
    D = np.ones((5, 5)) - np.eye(5)  # every merge at height 1
    Z = cl.linkage(D, "average")
    for k in range(1, 6):
        assert cl.cut(Z, k=k).max() == k


def test_check_matrix_refuses_bad_matrices():
    good = np.array([[0, 1.0], [1.0, 0]])
    cl.check_matrix(good)
    with pytest.raises(ValueError, match="symmetric"):
        cl.check_matrix(np.array([[0, 1.0], [2.0, 0]]))
    with pytest.raises(ValueError, match="diagonal"):
        cl.check_matrix(np.array([[1.0, 1.0], [1.0, 0]]))
    with pytest.raises(ValueError, match="NaN"):
        cl.check_matrix(np.array([[0, np.nan], [np.nan, 0]]))
    with pytest.raises(ValueError, match="negative"):
        cl.check_matrix(np.array([[0, -1.0], [-1.0, 0]]))
    with pytest.raises(ValueError, match="square"):
        cl.check_matrix(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="at least 2"):
        cl.check_matrix(np.zeros((1, 1)))
    with pytest.raises(ValueError):
        cl.linkage(good, "centroid")
    with pytest.raises(ValueError):
        cl.cut(cl.linkage(good), k=3)


def test_inputs_are_not_modified_and_output_is_deterministic():
    D, names, labels = blobs()
    D.setflags(write=False)
    a = cl.cluster_matrix(D, names, "ward", k=3, labels=labels)
    b = cl.cluster_matrix(D.copy(), list(names), "ward", k=3, labels=labels)
    for fmt in ("csv", "json"):
        assert cl.dumps_clustering(a, fmt) == cl.dumps_clustering(b, fmt)
    doc = json.loads(cl.dumps_clustering(a, "json", metric="shape", version="x"))
    assert doc["k"] == 3 and doc["metric"] == "shape"
    assert [r["name"] for r in doc["clusters"]] == names
    assert sorted(parse_newick(doc["newick"])) == sorted(names)


@settings(deadline=None, max_examples=30)
@given(st.integers(4, 14), st.integers(0, 10_000), st.sampled_from(cl.METHODS),
       st.integers(1, 4))
def test_partition_does_not_depend_on_input_order(n, seed, method, k):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    D = np.linalg.norm(X[:, None] - X[None], axis=-1)
    names = [f"m{i}" for i in range(n)]
    a = cl.cluster_matrix(D, names, method, k=k)
    perm = rng.permutation(n)
    b = cl.cluster_matrix(D[np.ix_(perm, perm)], [names[i] for i in perm], method, k=k)
    # the same partition of the names (scipy breaks exact ties by order; random X has none)
    part_a = {frozenset(np.array(names)[a.clusters == c]) for c in range(1, a.k + 1)}
    part_b = {frozenset(np.array(b.names)[b.clusters == c]) for c in range(1, b.k + 1)}
    assert part_a == part_b
    assert a.cophenetic == pytest.approx(b.cophenetic, abs=1e-9)
    # cluster numbers follow the first member: item 0 is always in cluster 1
    assert a.clusters[0] == 1
    assert set(a.clusters.tolist()) == set(range(1, a.k + 1))
    # merge heights never decrease (no inversions for these four methods)
    assert np.all(np.diff(a.Z[:, 2]) >= -1e-12)


# -- labels ----------------------------------------------------------------------------------

def test_read_labels_and_round_trip():
    text = "name\tlabel\n# a comment\n16_01\tjump\n\n16_15.amc\twalk\n"
    m = read_labels(text, "x.tsv")
    assert m == {"16_01": "jump", "16_15.amc": "walk"}
    assert read_labels(write_labels(m)) == m
    assert read_labels(write_labels(m, "made by hand\nsecond line")) == m
    assert match_labels(["data/16_01.amc", "16_15"], m) == ["jump", "walk"]


@pytest.mark.parametrize("text, line", [
    ("16_01\n", 1),
    ("name\tlabel\n16_01\tjump\n16_01\twalk\n", 3),
    ("a\tb\tc\n", 1),
    ("\tjump\n", 1),
])
def test_read_labels_refuses_bad_lines(text, line):
    with pytest.raises(MocapError) as e:
        read_labels(text, "bad.tsv")
    assert str(e.value).startswith(f"bad.tsv:{line}: ")


@settings(deadline=None, max_examples=60)
@given(st.text(alphabet="ab\t\n#_ 1", max_size=60))
def test_read_labels_on_damaged_input_raises_only_mocap_error(text):
    try:
        m = read_labels(text, "fuzz.tsv")
    except MocapError as e:
        assert str(e).startswith("fuzz.tsv")
    else:
        assert m and all(k and v for k, v in m.items())


def test_missing_labels_are_named():
    with pytest.raises(MocapError, match="16_02"):
        match_labels(["16_01", "16_02"], {"16_01": "jump"}, "l.tsv")


def test_figures_without_labels_and_side_by_side(tmp_path):
    pytest.importorskip("matplotlib")
    from mocapgeo.plot.cluster import save_cluster_figure, save_comparison_figure

    D, names, labels = blobs()
    plain = cl.cluster_matrix(D, names, "average", k=3)
    labelled = cl.cluster_matrix(D, names, "ward", k=3, labels=labels)
    save_cluster_figure(str(tmp_path / "one.svg"), plain, D, title="no labels")
    save_comparison_figure(str(tmp_path / "two.png"), [("a", plain), ("b", labelled)], "both")
    assert (tmp_path / "one.svg").read_text().lstrip().startswith("<?xml")
    assert (tmp_path / "two.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(MocapError):
        save_cluster_figure(str(tmp_path / "x.gif"), plain, D)


@pytest.mark.parametrize("D", [[[0.0, 1.0], [1.0, 0.0]],
                               [[0.0, 2.0, 2.0], [2.0, 0.0, 2.0], [2.0, 2.0, 0.0]]])
def test_undefined_cophenetic_correlation_is_none_not_nan(D):
    """Two items, or all pairs equally far: Pearson's r is undefined; the tree is still
    written, with null for it, never NaN."""
    names = [f"m{i}" for i in range(len(D))]
    c = cl.cluster_matrix(np.array(D), names, k=2)
    assert c.cophenetic is None
    text = cl.dumps_clustering(c, "json")
    assert "NaN" not in text and json.loads(text)["cophenetic_correlation"] is None
