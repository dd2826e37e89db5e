"""NumPy reference of planar-chain kinematics and dynamics, written from the thesis's
appendix B independently of osmc's Rust code.

* Forward kinematics by chaining the homogeneous transforms T_{i-1,i} (eq. B.1, B.2) and
  reading x, y, phi off T_{0,n} (eq. B.3).
* J and J̇ by differentiating that product exactly (product rule on the factors, whose
  derivatives in q_i are those of cos/sin), instead of the geometric cross-product formula
  that osmc uses.
* M = Σ_k m_k J_ckᵀ J_ck + I_k j_ωkᵀ j_ωk from the centre-of-mass Jacobians (same product
  differentiation); C from the Christoffel symbols of a central-difference ∂M/∂q;
  g = ∂V/∂q with V = Σ m_k g y_ck; τ = M q̈ + C q̇ + g; q̈ = M⁻¹(τ − C q̇ − g).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Step of the central differences of M (error O(h²) ≈ 1e-10 relative).
FD_STEP = 1e-5


@dataclass
class Chain:
    lengths: np.ndarray
    masses: np.ndarray
    com: np.ndarray  # (n, 2), link frame
    inertia: np.ndarray  # about the CoM
    gravity: float = 9.81

    @property
    def n(self) -> int:
        return len(self.lengths)


def _factor(q: float, length: float, order: int) -> np.ndarray:
    """order-th derivative in q of T(q) = [[c, -s, l c], [s, c, l s], [0, 0, 1]] (eq. B.1)."""
    # d^k/dq^k of (cos q, sin q) = (cos(q + kπ/2), sin(q + kπ/2)).
    c, s = np.cos(q + order * np.pi / 2), np.sin(q + order * np.pi / 2)
    last = 1.0 if order == 0 else 0.0
    return np.array([[c, -s, length * c], [s, c, length * s], [0.0, 0.0, last]])


def transform(ch: Chain, q: np.ndarray, upto: int, orders: dict[int, int] | None = None,
              com_link: int | None = None) -> np.ndarray:
    """T_{0,upto} = Π T_{i-1,i} with factor j differentiated orders[j] times.

    With com_link = k (1-based) the last factor is the link-k frame at its joint (rotation
    only, length 0) followed by a translation to its centre of mass, i.e. the pose of the
    CoM of link k; then upto must be k.
    """
    orders = orders or {}
    T = np.eye(3)
    for i in range(upto):
        length = 0.0 if (com_link is not None and i == upto - 1) else ch.lengths[i]
        T = T @ _factor(q[i], length, orders.get(i, 0))
    if com_link is not None:
        T = T @ np.array([[1.0, 0.0, ch.com[upto - 1][0]], [0.0, 1.0, ch.com[upto - 1][1]], [0.0, 0.0, 1.0]])
    return T


def forward_kinematics(ch: Chain, q) -> np.ndarray:
    T = transform(ch, np.asarray(q, float), ch.n)
    return np.array([T[0, 2], T[1, 2], np.arctan2(T[1, 0], T[0, 0])])


def joint_positions(ch: Chain, q) -> np.ndarray:
    q = np.asarray(q, float)
    return np.array([transform(ch, q, i)[:2, 2] for i in range(ch.n + 1)])


def _point_jacobian(ch: Chain, q, upto: int, com_link: int | None = None) -> np.ndarray:
    """2 × n Jacobian of the origin of T_{0,upto} (or a CoM) by exact product differentiation."""
    J = np.zeros((2, ch.n))
    for j in range(upto):
        J[:, j] = transform(ch, q, upto, {j: 1}, com_link)[:2, 2]
    return J


def jacobian(ch: Chain, q, task: str = "xy") -> np.ndarray:
    q = np.asarray(q, float)
    full = np.vstack([_point_jacobian(ch, q, ch.n), np.ones((1, ch.n))])
    return full[task_rows(task)]


def jacobian_dot(ch: Chain, q, qd, task: str = "xy") -> np.ndarray:
    """J̇ = Σ_k ∂J/∂q_k q̇_k with ∂²T/∂q_j∂q_k from the differentiated factors."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    full = np.zeros((3, ch.n))
    for j in range(ch.n):
        for k in range(ch.n):
            orders = {j: 2} if j == k else {j: 1, k: 1}
            full[:2, j] += transform(ch, q, ch.n, orders)[:2, 2] * qd[k]
    return full[task_rows(task)]


def task_rows(task: str) -> list[int]:
    rows, rest = [], task
    while rest:
        if rest.startswith("phi"):
            rows.append(2)
            rest = rest[3:]
        else:
            rows.append({"x": 0, "y": 1}[rest[0]])
            rest = rest[1:]
    return rows


def com_positions(ch: Chain, q) -> np.ndarray:
    q = np.asarray(q, float)
    return np.array([transform(ch, q, k, com_link=k)[:2, 2] for k in range(1, ch.n + 1)])


def mass_matrix(ch: Chain, q) -> np.ndarray:
    q = np.asarray(q, float)
    M = np.zeros((ch.n, ch.n))
    for k in range(1, ch.n + 1):
        Jc = _point_jacobian(ch, q, k, com_link=k)
        jw = np.array([1.0] * k + [0.0] * (ch.n - k))
        M += ch.masses[k - 1] * Jc.T @ Jc + ch.inertia[k - 1] * np.outer(jw, jw)
    return M


def coriolis_matrix(ch: Chain, q, qd) -> np.ndarray:
    """C_ij = Σ_l Γ_ijl q̇_l, Γ_ijl = ½(∂_l M_ij + ∂_j M_il − ∂_i M_jl), ∂M by central differences."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    n = ch.n
    dM = np.zeros((n, n, n))  # dM[l] = ∂M/∂q_l
    for l in range(n):
        e = np.zeros(n)
        e[l] = FD_STEP
        dM[l] = (mass_matrix(ch, q + e) - mass_matrix(ch, q - e)) / (2 * FD_STEP)
    C = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            for l in range(n):
                C[i, j] += 0.5 * (dM[l][i, j] + dM[j][i, l] - dM[i][j, l]) * qd[l]
    return C


def potential_energy(ch: Chain, q) -> float:
    return float(sum(m * ch.gravity * c[1] for m, c in zip(ch.masses, com_positions(ch, q))))


def gravity_torques(ch: Chain, q) -> np.ndarray:
    """∂V/∂q, with ∂y_ck/∂q from the CoM Jacobians."""
    q = np.asarray(q, float)
    return sum(ch.masses[k - 1] * ch.gravity * _point_jacobian(ch, q, k, com_link=k)[1] for k in range(1, ch.n + 1))


def kinetic_energy(ch: Chain, q, qd) -> float:
    qd = np.asarray(qd, float)
    return float(0.5 * qd @ mass_matrix(ch, q) @ qd)


def inverse_dynamics(ch: Chain, q, qd, qdd) -> np.ndarray:
    return mass_matrix(ch, q) @ qdd + coriolis_matrix(ch, q, qd) @ qd + gravity_torques(ch, q)


def forward_dynamics(ch: Chain, q, qd, tau) -> np.ndarray:
    return np.linalg.solve(mass_matrix(ch, q), tau - coriolis_matrix(ch, q, qd) @ qd - gravity_torques(ch, q))


def random_chain(rng: np.random.Generator, n: int, gravity: float = 9.81) -> Chain:
    lengths = rng.uniform(0.2, 1.0, n)
    return Chain(
        lengths=lengths,
        masses=rng.uniform(0.3, 3.0, n),
        com=np.column_stack([rng.uniform(0.0, 1.0, n) * lengths, rng.uniform(-0.15, 0.15, n)]),
        inertia=rng.uniform(0.005, 0.3, n),
        gravity=gravity,
    )


def urdf(ch: Chain, name: str = "planar") -> str:
    """The chain as URDF: revolute joints about z, link frames at the joints, a fixed tip."""
    parts = [f'<robot name="{name}">', '  <link name="base"/>']
    for i in range(ch.n):
        x = 0.0 if i == 0 else float(ch.lengths[i - 1])
        parent = "base" if i == 0 else f"link{i}"
        I = float(ch.inertia[i])
        parts += [
            f'  <joint name="joint{i + 1}" type="revolute">',
            f'    <parent link="{parent}"/><child link="link{i + 1}"/>',
            f'    <origin xyz="{x!r} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>',
            '    <limit lower="-3.14159" upper="3.14159" effort="100" velocity="10"/>',
            "  </joint>",
            f'  <link name="link{i + 1}">',
            "    <inertial>",
            f'      <origin xyz="{float(ch.com[i][0])!r} {float(ch.com[i][1])!r} 0" rpy="0 0 0"/>',
            f'      <mass value="{float(ch.masses[i])!r}"/>',
            f'      <inertia ixx="{I!r}" ixy="0" ixz="0" iyy="{I!r}" iyz="0" izz="{I!r}"/>',
            "    </inertial>",
            "  </link>",
        ]
    parts += [
        '  <joint name="tip_joint" type="fixed">',
        f'    <parent link="link{ch.n}"/><child link="tip"/>',
        f'    <origin xyz="{float(ch.lengths[-1])!r} 0 0" rpy="0 0 0"/>',
        "  </joint>",
        '  <link name="tip"/>',
        "</robot>",
    ]
    return "\n".join(parts) + "\n"


# --- learned coordinates: a tanh MLP (thesis eq. 5.5) and its weight file -------------


def random_mlp(rng: np.random.Generator, sizes: list[int]) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(rng.normal(0, 1 / np.sqrt(a), (b, a)), rng.normal(0, 0.3, b)) for a, b in zip(sizes[:-1], sizes[1:])]


def mlp_value_and_jacobian(layers, q, offset=None, scale=None):
    """φ(q) and N(q) by the chain rule: tanh hidden layers, linear output layer."""
    q = np.asarray(q, float)
    n = len(q)
    offset = np.zeros(n) if offset is None else np.asarray(offset)
    scale = np.ones(n) if scale is None else np.asarray(scale)
    a, D = (q - offset) * scale, np.diag(scale)
    for i, (W, b) in enumerate(layers):
        z, D = W @ a + b, W @ D
        if i < len(layers) - 1:
            a, D = np.tanh(z), (1 - np.tanh(z) ** 2)[:, None] * D
        else:
            a = z
    return a, D


def mlp_jacobian_dot_times(layers, q, qd, offset=None, scale=None, h=1e-5):
    """Ṅ q̇ = d/dt N(q + t q̇) q̇ at t = 0, by central differences."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    Np = mlp_value_and_jacobian(layers, q + h * qd, offset, scale)[1]
    Nm = mlp_value_and_jacobian(layers, q - h * qd, offset, scale)[1]
    return (Np - Nm) @ qd / (2 * h)


def write_weights(path, layers, chain: Chain, task: str, metric: str = "inverse_mass",
                  normalisation=None, dtype: str = "F64", training=None) -> None:
    """A safetensors file in the agreed format (docs/weights.md), written by hand."""
    import json
    import struct

    np_dtype = {"F64": "<f8", "F32": "<f4"}[dtype]
    header, blobs, offset = {}, [], 0
    for i, (W, b) in enumerate(layers):
        for name, arr in [(f"layers.{i}.weight", W), (f"layers.{i}.bias", b)]:
            data = np.ascontiguousarray(arr, dtype=np_dtype).tobytes()
            header[name] = {"dtype": dtype, "shape": list(arr.shape), "data_offsets": [offset, offset + len(data)]}
            blobs.append(data)
            offset += len(data)
    meta = {
        "format_version": 1,
        "robot": {
            "lengths": [float(x) for x in chain.lengths],
            "masses": [float(x) for x in chain.masses],
            "com": [[float(x) for x in c] for c in chain.com],
            "inertia": [float(x) for x in chain.inertia],
            "gravity": float(chain.gravity),
        },
        "task": task,
        "metric": metric,
        "activation": "tanh",
        "normalisation": normalisation,
        "training": training or {"note": "written by the osmc-py tests"},
    }
    header["__metadata__"] = {"osmc": json.dumps(meta)}
    h = json.dumps(header).encode()
    h += b" " * ((8 - len(h) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)) + h + b"".join(blobs))
