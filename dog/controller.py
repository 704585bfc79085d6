"""The neural controller's layout: inputs, outputs, genome, and the CPG-to-joint mapping.

Inputs (all in [-1, 1] or close; IN_* indices): light (horizontal distance / 5 m, cos and sin of the
bearing to the light, left and right intensities), tilt (sin theta_x, sin theta_z as in eq. 9, roll
and pitch / (pi/2)), torso height / 0.3 m, whether the torso is in water, the 16 leg joint angles
(rad / (pi/2), legs LF RF LH RH, joints root_x root_z upper_z lower_z), 4 foot contacts, and the 4
oscillators' y (phase information). Outputs (tanh, then mapped into safe ranges): mu for each leg
(per-leg amplitude: turning comes from left/right differences), omega_stance, omega_swing, the
3 torso joint targets and the 3 neck joint targets, and, beyond the report, per leg an abduction
target (root_x, within +-30 deg) and a stride offset (added to root_z, within +-60 deg): without
them a dog lying on its side could only paddle parallel to the ground.

Joint targets from the CPG, per leg i (documented in docs/dog.md):
  root_z  = offset_i + x_i                                    (swing the leg fore and aft)
  upper_z = flex_i * lift * max(0, -y_i)                       (bend the middle joint in swing)
  lower_z = -flex_i * lift * max(0, -y_i) / 2                  (and the lower joint, opposite)
  root_x  = abduction_i                                        (from the ANN, not the CPG)
with x_i, y_i in radians (the limit cycle radius sqrt(mu_i) is the swing amplitude) and
flex_i = +1 for fore legs, -1 for hind legs (their middle joints bend the other way), and the lift
gain ``CPGParams.lift`` (2.5): with lift 1 a 0.27 rad swing bent the knee by at most 0.27 rad and
raised the paw by about 3 mm, so the feet dragged through the swing; measured over 8 s of fixed
outputs (12 settings around the neutral genome) the farthest forward run was 0.55 m with lift 1
and 1.9 m with lift 2.5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

N_LIGHT, N_TILT = 5, 4
IN_LIGHT, IN_TILT = 0, 5
IN_HEIGHT, IN_WATER = 9, 10
IN_JOINTS = 11  # 16 values
IN_FEET = 27  # 4 values
IN_CPG = 31  # 4 values
N_IN = 35
OUT_MU, OUT_WST, OUT_WSW, OUT_TORSO, OUT_NECK, OUT_ABD, OUT_OFFSET = 0, 4, 5, 6, 9, 12, 16
N_OUT = 20

# safe ranges of the mapped outputs
MU_RANGE = (0.0, 0.36)  # swing amplitude up to 0.6 rad
OMEGA_RANGE = (np.pi, 6 * np.pi)  # half-periods from 1 s down to 1/6 s


# What the report's network reads and sets (docs/report.md, section 4): the light, the tilt and the
# leg joint angles in; one amplitude for every leg, the two frequencies and the torso and neck
# angles out. The extended interface (the default) adds the torso height, the water sensor, the feet
# and the oscillators' phases as inputs, and per-leg amplitudes, abductions and stride offsets as
# outputs.
REPORT_INPUTS = tuple(range(IN_LIGHT, IN_LIGHT + N_LIGHT)) + tuple(range(IN_TILT, IN_TILT + N_TILT)) \
    + tuple(range(IN_JOINTS, IN_JOINTS + 16))
INTERFACES = ("extended", "report")


@dataclass(frozen=True)
class ControllerSpec:
    """Sizes of the feed-forward network (tanh in every layer) and its interface: "extended" (every
    sensor in, every control out) or "report" (REPORT_INPUTS in; one amplitude for the four legs,
    the frequencies, torso and neck out; the abductions held at the neutral splay, no stride offsets)."""

    hidden: tuple = (16,)
    interface: str = "extended"

    def __post_init__(self):
        if self.interface not in INTERFACES:
            raise ValueError(f"unknown controller interface {self.interface!r}; choose {', '.join(INTERFACES)}")

    @property
    def inputs(self) -> tuple:
        """The sensor indices (IN_*) the network reads, in order."""
        return tuple(range(N_IN)) if self.interface == "extended" else REPORT_INPUTS

    @property
    def n_outputs(self) -> int:
        return N_OUT if self.interface == "extended" else OUT_ABD - OUT_MU - 3

    @property
    def output_map(self) -> tuple:
        """Per control output (OUT_*), the network output that sets it, or -1 where it is held at
        ``fixed_outputs``'s raw value."""
        if self.interface == "extended":
            return tuple(range(N_OUT))
        return (0, 0, 0, 0) + tuple(range(1, OUT_ABD - 3)) + (-1,) * (N_OUT - OUT_ABD)

    @property
    def fixed_outputs(self) -> tuple:
        """Raw (tanh) values of the outputs the network does not set: the neutral splay, no offset."""
        f = np.zeros(N_OUT)
        if self.interface == "report":
            f[OUT_ABD:OUT_ABD + 4] = NEUTRAL_RAW[OUT_ABD:OUT_ABD + 4]
        return tuple(float(x) for x in f)

    @property
    def layers(self) -> tuple:
        return (len(self.inputs), *self.hidden, self.n_outputs)

    @property
    def genome_length(self) -> int:
        n = 0
        for a, b in zip(self.layers[:-1], self.layers[1:]):
            n += a * b + b
        return n

    def unpack(self, genome: np.ndarray):
        """[(W (out, in), b (out,)), ...] from a flat genome (row-major weights, then biases)."""
        g = np.asarray(genome, float)
        if g.shape[-1] != self.genome_length:
            raise ValueError(f"genome has {g.shape[-1]} values, the controller needs {self.genome_length}")
        out, k = [], 0
        for a, b in zip(self.layers[:-1], self.layers[1:]):
            W = g[..., k:k + a * b].reshape(*g.shape[:-1], b, a)
            k += a * b
            out.append((W, g[..., k:k + b]))
            k += b
        return out

    def io_table(self) -> np.ndarray:
        """The kernel's view of the interface (dog.kernels.func_ann): the input sensor indices
        (N_IN, padded with -1), the output map (N_OUT) and the fixed raw outputs (N_OUT)."""
        ins = np.full(N_IN, -1.0)
        ins[:len(self.inputs)] = self.inputs
        return np.concatenate([ins, self.output_map, self.fixed_outputs])


# the neutral prior (evolution's starting mean, see neutral_genome): small steps, legs splayed outwards
NEUTRAL_MU_RAW = -0.8  # mu = 0.018: a 0.13 rad swing
NEUTRAL_ABD_RAW = 0.7  # 21 degrees of abduction, outwards (root_x > 0 spreads a left leg, < 0 a right one)
# every control output's raw value at the neutral genome: those two, every other target 0, the
# frequencies mid-range
NEUTRAL_RAW = tuple(NEUTRAL_MU_RAW if OUT_MU <= k < OUT_MU + 4 else
                    NEUTRAL_ABD_RAW * (1.0 if (k - OUT_ABD) % 2 == 0 else -1.0) if OUT_ABD <= k < OUT_ABD + 4 else 0.0
                    for k in range(N_OUT))


def neutral_genome(spec: ControllerSpec) -> np.ndarray:
    """Zero weights and output biases that give a calm standing trot: a small swing amplitude and the
    legs splayed 21 degrees outwards. Measured on flat ground (2 ms, trot, 12 s): with the legs
    straight down a 0.27 rad trot rolls the dog onto its side within 4 s; a 0.13 rad trot with 15 to
    27 degrees of splay keeps its feet for 12 s, a 0.2 rad one falls within 5 to 8 s; legs turned
    inwards fall within 0.7 s. Evolution starts around this genome so that its first generations are
    not spent learning not to cross its legs; everything else (walking, turning, standing up) is
    left to evolution."""
    g = np.zeros(spec.genome_length)  # with zero weights every hidden unit is tanh(0) = 0
    bias = g[-spec.n_outputs:]  # the output layer's biases come last
    want = np.arctanh(NEUTRAL_RAW)  # per control output; those the network does not set are held (fixed_outputs)
    for o, src in enumerate(spec.output_map):
        if src >= 0:
            bias[src] = want[o]
    return g


def ann_forward(spec: ControllerSpec, genome, inputs):
    """Plain numpy forward pass: genome (..., G), sensors (..., N_IN) -> raw outputs (..., N_OUT) in
    (-1, 1), through the spec's interface."""
    h = np.asarray(inputs, float)[..., list(spec.inputs)]
    for W, b in spec.unpack(genome):
        h = np.tanh(np.einsum("...oi,...i->...o", W, h) + b)
    src = np.asarray(spec.output_map)
    raw = np.broadcast_to(np.asarray(spec.fixed_outputs), (*h.shape[:-1], N_OUT)).copy()
    raw[..., src >= 0] = h[..., src[src >= 0]]
    return raw


def map_outputs(raw):
    """Raw tanh outputs -> mu (4,), omega_stance, omega_swing, torso (3,), neck (3,) targets (rad)
    (the abduction and stride offsets are 30 and 60 degrees times their raw outputs)."""
    raw = np.asarray(raw, float)
    u = 0.5 * (raw + 1.0)
    mu = MU_RANGE[0] + (MU_RANGE[1] - MU_RANGE[0]) * u[..., OUT_MU:OUT_MU + 4]
    wst = OMEGA_RANGE[0] + (OMEGA_RANGE[1] - OMEGA_RANGE[0]) * u[..., OUT_WST]
    wsw = OMEGA_RANGE[0] + (OMEGA_RANGE[1] - OMEGA_RANGE[0]) * u[..., OUT_WSW]
    torso = np.deg2rad(45.0) * raw[..., OUT_TORSO:OUT_TORSO + 3]
    neck = np.deg2rad([5.0, 50.0, 30.0]) * raw[..., OUT_NECK:OUT_NECK + 3]
    return mu, wst, wsw, torso, neck
