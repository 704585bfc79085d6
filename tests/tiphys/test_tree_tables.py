"""The tree tables the step's kernels walk: per-dof ancestor and descendant lists and the local-array size class."""

import os
import warnings

import numpy as np

import tiphys
from tiphys import layout as L
from tiphys.model import pack_model

ASSET = os.path.join(os.path.dirname(tiphys.__file__), "assets", "quadruped.xml")


def _models():
    from dog.build import build_dog

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [tiphys.load_mjcf(ASSET), build_dog(ground=True)]


def test_ancestor_lists_are_the_parent_chains():
    """Every dof's DI_DEPTH ancestors (columns DI_ANC...) are its chain of parent links, nearest
    first, padded with -1: the solves and the factorisation walk them instead of the links, and
    must visit the same dofs in the same order (the same arithmetic, bit for bit)."""
    for m in _models():
        dof_i = pack_model(m)["dof_i"]
        assert dof_i.shape[0] == m.nv and dof_i.shape[1] >= L.DI_ANC + 1
        assert np.array_equal(dof_i[:, L.DI_PARENT], m.dof_parent)
        for d in range(m.nv):
            chain, p = [], int(m.dof_parent[d])
            while p >= 0:
                chain.append(p)
                p = int(m.dof_parent[p])
            n = int(dof_i[d, L.DI_DEPTH])
            assert n == len(chain)
            assert list(dof_i[d, L.DI_ANC:L.DI_ANC + n]) == chain
            assert np.all(dof_i[d, L.DI_ANC + n:dof_i[d, L.DI_DESC]] == -1)


def test_descendant_lists_are_the_dofs_whose_chains_contain_it():
    """Every dof's DI_NDESC descendants (from column DI_DESC on) are exactly the dofs that have it
    among their ancestors, in increasing order: the factorization takes the updates of a row from
    them and must miss none. Also where dofs are not numbered by subtrees (bodies added to the
    builder out of depth-first order)."""
    b = tiphys.ModelBuilder()
    a1 = b.add_body(pos=(0, 0, 1))
    b.add_hinge(a1, axis=(0, 1, 0))
    a2 = b.add_body(pos=(1, 0, 1))
    b.add_hinge(a2, axis=(0, 1, 0))
    c1 = b.add_body(a1, pos=(0, 0, -0.5))  # a child of the first body, numbered after the second
    b.add_hinge(c1, axis=(1, 0, 0))
    for body in (a1, a2, c1):
        b.add_geom(body, "sphere", size=(0.1,), density=1000)
    for m in _models() + [b.finalize()]:
        dof_i = pack_model(m)["dof_i"]
        anc = [list(dof_i[k, L.DI_ANC:L.DI_ANC + dof_i[k, L.DI_DEPTH]]) for k in range(m.nv)]
        for d in range(m.nv):
            expect = [k for k in range(m.nv) if d in anc[k]]
            n, c0 = int(dof_i[d, L.DI_NDESC]), int(dof_i[d, L.DI_DESC])
            assert list(dof_i[d, c0:c0 + n]) == expect
            assert np.all(dof_i[d, c0 + n:] == -1)


def test_a_free_body_and_its_leg_chain_have_the_expected_depths():
    """On the benchmark quadruped the floating base's six dofs form a chain (depths 0..5) and a
    hip hinge hangs below all six (depth 6): the ancestor lists reproduce the tree, not just a
    consistent table."""
    m = tiphys.load_mjcf(ASSET)
    dof_i = pack_model(m)["dof_i"]
    assert list(dof_i[:6, L.DI_DEPTH]) == [0, 1, 2, 3, 4, 5]
    assert int(dof_i[6, L.DI_DEPTH]) == 6 and list(dof_i[6, L.DI_ANC:L.DI_ANC + 6]) == [5, 4, 3, 2, 1, 0]
