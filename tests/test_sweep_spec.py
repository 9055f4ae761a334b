"""Sweep specs: parsing, name resolution, the Latin hypercube, one-line errors naming the key."""

import numpy as np
import pytest

from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import points, settings
from qc_mujoco.analyses.sweep.spec import parse_spec

EXAMPLE = """
scenario = "pothole"
[grid]                 # every combination is one run
vehicle = ["ice", "ev"]
speed = [2.0, 5.0]
m_wheel = [40.0, 60.0]
[fixed]
duration = 2.0
"""


def test_example_expands_to_eight_runs_in_grid_order():
    spec = parse_spec(EXAMPLE)
    assert spec.axes == ("vehicle", "speed", "m_wheel")
    configs = points.expand(spec)
    assert len(configs) == spec.size == 8
    assert [c.index for c in configs] == list(range(8))
    # Last axis fastest, as itertools.product.
    assert [dict(c.axes)["m_wheel"] for c in configs[:2]] == [40.0, 60.0]
    assert configs[0].vehicle == "ice" and configs[-1].vehicle == "ev"
    assert dict(configs[0].options) == {"speed": 2.0, "duration": 2.0}
    assert dict(configs[0].params) == {"m_wheel": 40.0}
    assert len({c.run_id for c in configs}) == 8


def test_run_id_hashes_the_resolved_configuration():
    # The same run reached two ways (a default given explicitly) has the same id; a
    # different value a different one.
    a = points.expand(parse_spec('scenario = "pothole"\n[fixed]\nspeed = 2.0\ndepth = 0.1\n'))[0]
    b = points.expand(parse_spec('scenario = "pothole"\n[fixed]\nspeed = 2\n'))[0]
    c = points.expand(parse_spec('scenario = "pothole"\n[fixed]\nspeed = 2.0\ndepth = 0.11\n'))[0]
    assert a.run_id == b.run_id != c.run_id
    d = points.expand(parse_spec('scenario = "pothole"\n[fixed]\nspeed = 2.0\nsolref = [0.002, 1.0]\n'))[0]
    assert d.run_id != a.run_id and d.engine.solref == (0.002, 1.0)


def test_names_resolve_to_their_kind():
    spec = parse_spec('scenario = "iso_road"\n[grid]\nseed = [0, 1]\nintegrator = ["RK4", "Euler"]\n'
                      'k_susp = [3e4, 4e4]\n[fixed]\nroad_class = "B"\ntimestep = 5e-4\ntread_mass = 0.2\n'
                      'solimp = [0.9, 0.95, 0.001]\nduration = 1.0\n')
    c = points.expand(spec)[0]
    assert dict(c.options) == {"seed": 0, "road_class": "B", "duration": 1.0}
    assert dict(c.params) == {"k_susp": 3e4}
    assert c.engine == settings.EngineSettings(integrator="RK4", timestep=5e-4, tread_mass=0.2,
                                               solimp=(0.9, 0.95, 0.001))


def test_latin_hypercube_one_sample_per_stratum_and_reproducible():
    text = ('scenario = "pothole"\n[grid]\nvehicle = ["ice", "ev"]\n[random]\nsamples = 10\nseed = 3\n'
            '[random.ranges]\nk_susp = [2e4, 6e4]\nspeed = [1.0, 3.0]\n')
    configs = points.expand(parse_spec(text))
    assert len(configs) == 20
    k = np.array([dict(c.axes)["k_susp"] for c in configs[:10]])
    v = np.array([dict(c.axes)["speed"] for c in configs[:10]])
    # Latin hypercube: each of the 10 equal strata of each range holds exactly one sample.
    assert sorted(np.floor((k - 2e4) / 4e3).astype(int)) == list(range(10))
    assert sorted(np.floor((v - 1.0) / 0.2).astype(int)) == list(range(10))
    # The same samples for every grid point (common random numbers), and the same seed
    # draws them again.
    assert [dict(c.axes)["k_susp"] for c in configs[10:]] == list(k)
    again = points.expand(parse_spec(text))
    assert [c.run_id for c in again] == [c.run_id for c in configs]


BAD = [
    ("unknown-name", EXAMPLE.replace("m_wheel", "m_wheels"), r"^spec: grid\.m_wheels: unknown name; available: "),
    ("empty-axis", EXAMPLE.replace("[40.0, 60.0]", "[]"), r"^spec: grid\.m_wheel: empty axis"),
    ("not-a-list", EXAMPLE.replace("[40.0, 60.0]", "40.0"), r"^spec: grid\.m_wheel: expected a list"),
    ("repeated", EXAMPLE.replace("[40.0, 60.0]", "[40.0, 40.0]"), r"^spec: grid\.m_wheel: repeated value"),
    ("bad-vehicle", EXAMPLE.replace('"ice", "ev"', '"ice", "tesla"'), r"^spec: grid\.vehicle: unknown vehicle 'tesla'"),
    ("twice", EXAMPLE + "speed = 3.0\n", r"^spec: fixed\.speed: 'speed' is already set in \[grid\]"),
    ("option-of-other-scenario", EXAMPLE + "road_class = 'C'\n", r"^spec: fixed\.road_class: unknown name"),
    ("no-scenario", "[grid]\nspeed = [1.0]\n", r"^spec: scenario: missing"),
    ("bad-scenario", 'scenario = "pothol"\n', r"^spec: scenario: unknown scenario 'pothol'; available: "),
    ("top-level", EXAMPLE + "[gird]\n", r"^spec: gird: unknown key"),
    ("range-order", 'scenario = "pothole"\n[random]\nsamples = 4\n[random.ranges]\nspeed = [3.0, 1.0]\n',
     r"^spec: random\.ranges\.speed: needs lo < hi, got \[3, 1\]"),
    ("range-shape", 'scenario = "pothole"\n[random]\nsamples = 4\n[random.ranges]\nspeed = [1.0]\n',
     r"^spec: random\.ranges\.speed: expected \[lo, hi\]"),
    ("range-text", 'scenario = "pothole"\n[random]\nsamples = 4\n[random.ranges]\nvehicle = [1.0, 2.0]\n',
     r"^spec: random\.ranges\.vehicle: ranges apply to real-valued names only"),
    ("samples", 'scenario = "pothole"\n[random]\nsamples = 0\n[random.ranges]\nspeed = [1.0, 2.0]\n',
     r"^spec: random\.samples: must be a positive integer"),
    ("solref-shape", EXAMPLE + "solref = [0.02]\n", r"^spec: fixed\.solref: expected 2 finite numbers"),
    ("toml", "scenario = \n", r"^spec: not valid TOML"),
    # Checked per run, before any work: the run is named by its values.
    ("too-deep", EXAMPLE + "depth = 0.2\n", r"^spec: run 0 \(vehicle=ice, .*\): depth must be at most half the wheel"),
    ("bad-param", EXAMPLE.replace("[40.0, 60.0]", "[40.0, -5.0]"), r"^spec: run 1 \(.*m_wheel=-5.0.*\): .*m_wheel"),
    ("contact-on-kinematic", 'scenario = "road_step"\n[fixed]\nsolref = [0.02, 1.0]\n',
     r"^spec: run 0 \(solref=\(0.02, 1.0\)\): solref, solimp and tread_mass apply to terrain scenarios only"),
    ("tread-mass", EXAMPLE + "tread_mass = 10.0\n", r"^spec: run 0 .*: tread_mass must be in \(0, m_wheel / 10\]"),
]


@pytest.mark.parametrize("text,match", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_specs_give_one_line_naming_the_key(text, match):
    with pytest.raises(QcError, match=match) as info:
        points.expand(parse_spec(text))
    assert "\n" not in str(info.value)


def test_chunks_bound_items_and_cost():
    from qc_mujoco.pipeline.executor import chunks

    costs = [1.0] * 8
    assert chunks(costs, 3) == [[0, 1, 2], [3, 4, 5], [6, 7]]
    assert [len(c) for c in chunks(costs, 8, max_cost=2.5)] == [2, 2, 2, 2]
    assert chunks(costs, 8, max_cost=0.5) == [[i] for i in range(8)]  # a costlier item goes alone
    assert chunks([], 3) == []


def test_guided_chunks_shrink_at_the_tail():
    # 200 equal items on 2 workers: whole chunks of 16 while there is plenty left, then each
    # chunk at most the cost left / (GUIDED x workers), down to single items at the end, so
    # the workers' last chunks end within one item of each other.
    from qc_mujoco.pipeline.executor import GUIDED, chunks

    sizes = [len(c) for c in chunks([1.0] * 200, 16, max_cost=float("inf"), workers=2)]
    assert sum(sizes) == 200 and sizes[0] == 16
    assert sizes == sorted(sizes, reverse=True) and sizes[-4:] == [1, 1, 1, 1]
    left = 200
    for k in sizes:
        assert k == 1 or k <= left / (GUIDED * 2), (k, left)
        left -= k
    flat = [i for chunk in chunks([1.0] * 200, 16, max_cost=float("inf"), workers=2) for i in chunk]
    assert flat == list(range(200))
    # The cost bound too: 0.3 s items, at most 3 s a chunk, so 10 per chunk before the tail.
    default = [len(c) for c in chunks([0.3] * 200, 16, max_cost=3.0, workers=2)]
    assert max(default) == 10 and default[-1] == 1 and sum(default) == 200
