#!/usr/bin/env python3
"""Independent cross-check of the nonlinear loaded tire with CalculiX (ccx).

The Brewer tire (`cases/brewer-32x8.8.json`: its meridian, hinged beads) at 95 psi,
pressed on a rigid flat frictionless road to given deflections, in 3-D with NLGEOM:

- the wall as in `scripts/calculix-inflation.py`: a stiff core (0.02 in) between two
  skins (0.27 in in all), each layer orthotropic in meridian and hoop axes with no
  Poisson coupling to the normal, so that the layers' sums are the spec's A and D
  exactly; B16, B26 are left out (the layers have no coupling), and carcass is
  compared on the same ABD without them;
- C3D20R quadratic bricks, four through the wall (skin, core, core, skin), each
  element's material axes along the meridian and around the axis at its centre;
- the pressure on the deformed mid-surface (the inner face of the elements just
  outside it), following the deformation;
- hinged beads as carcass holds them: the mid-surface line of each bead held in all
  three directions, the wall free to turn about it;
- the road a rigid flat plate (a slab of C3D8 bricks whose every node is prescribed),
  frictionless face-to-face penalty contact (`PRESSURE-OVERCLOSURE=LINEAR`) with the
  wall's outer face;
- a quarter of the tire: without B16, B26 the laminate is orthotropic and the tire
  symmetric about the plane through the axis and the contact centre (y = 0) and
  about its equatorial plane (z = 0); the model holds the half circumference from
  the contact centre (theta = 0) round to the top (theta = 180 degrees) and the
  meridian from the start bead to the crown, with symmetry conditions on all three
  cut planes.

One deck: the inflation (its crown growth beside the axisymmetric CAX8 figure of
`calculix-inflation.expected.json`, a check of the 3-D deck), then the road, which
starts just outside the inflated outer radius, moved to each deflection in a step of
its own. Read back at the end of each step: the road's vertical force (the plate's
reactions, times 4 for the whole tire), the deflection actually reached (the road's
travel from the outer face's largest radius at the end of the inflation), and the
patch: the region of the wall's outer face in contact (overclosed by at least the
penalty's overclosure under 1 psi), sampled on every face of the outer surface by its
own quadratic shape functions on the deformed positions; its length and width (its
extent along the road and across it), its area projected on the road, and the mean
contact pressure, load over area.

The shell variant (`ELEMENT=S8R`): the same mid-surface, beads, road and contact in
8-node shells with reduced integration on the mid-surface, each a `*SHELL SECTION,
COMPOSITE` of the three layers above (skin 0.125, core 0.02, skin 0.125 in, the same
materials and axes). CalculiX 2.20 expands every S8R into one C3D20R brick through
the thickness, its nodes at half the thickness either side of the reference surface
(the nodes given, here the mid-surface: OFFSET=0, the default; an OFFSET would move
the brick off it, 0.5 making the given surface the brick's top), and integrates a
composite with two points across each layer, so the layers' sums are the spec's A and
D exactly and B = 0 (`ShellDeck` checks them by that rule). What the expansion means
here, from the manual and the source (dloads.f, gen3dboun.f):

- pressure: a shell's `P` acts on the expanded brick's face 1, the face on the
  negative side of the shell's normal, not on the reference surface; so no shell
  pressure can act on the mid-surface. `PRESSURE_FACE=inner` (the default) orders
  the nodes with the normal out of the tire and pushes on the inner face,
  `PRESSURE_FACE=outer` turns the normal into the tire and pulls on the outer face;
  each is scaled by the undeformed mid-surface's area over that face's, so that its
  force is the mid-surface's before the wall deforms. What remains is the half
  thickness times the change of the wall's curvature, of opposite sign on the two
  faces (inflation crown growth -1.6% and +2.0% against the axisymmetric CAX8 at 12
  x 15); their mean is the mid-surface pressure to second order (+0.2%);
- contact: a shell's faces 1 and 2 (NEG, POS) are the expanded brick's, so the
  contact is on the face on the tire's outer side (S2 for `inner`, S1 for `outer`),
  the wall's outer face, as in the solid deck;
- supports: a shell node's translation held holds the mean of its expanded nodes
  through the thickness (a hinge, by MPCs): that is the bead; a rotation held is a
  mean-rotation MPC, with which the face-to-face contact did not converge here. So
  the cut planes hold the expanded nodes themselves, in every step after a first step
  without load in which CalculiX expands the shells; their numbers are read from the
  .12d file of a run of the same model without analysis (and checked against the
  full run's);
- output: a shell node's displacement is the mean of its expanded nodes on faces 1
  and 2, the mid-surface's; the outer face is taken as the deformed mid-surface moved
  out by the half-thickness along its normal (the wall's transverse stiffness keeps
  the thickness and the normal within 3e-5 in under the patch's pressure, a twentieth
  of the penalty's overclosure);
- normals: CalculiX's own from the elements' geometry (a `*NORMAL` card for every
  node of every element crashes ccx 2.20).

carcass is run on the same ABD without B16, B26 with `--tread-offset` equal to the
wall's half-thickness (its contact surface is the outer face):

  scripts/calculix-contact.py [--write-only] [--reuse] [--no-save] [--out DIR]
      [--deflections 0.5,1] [--carcass target/release/carcass]
  scripts/calculix-contact.py --table

(`--reuse` reads the results of an earlier run of the same deck in DIR; `--table`
prints the stored runs as the README's mesh-study table, at the reference run's
deflections.)

(environment: `ELEMENT=C3D20R` or `S8R`, `PRESSURE_FACE=inner` or `outer` for S8R,
`MERIDIAN=24`, `AROUND=30`, the elements along the half meridian and the half
circumference, the patch's 18 degrees in `18 AROUND / 30` equal elements;
`OMP_NUM_THREADS=1` is set for ccx.) The FE run takes minutes and is not part of CI;
the reference run (C3D20R, 24 x 30) stores its figures at the top of
`scripts/calculix-contact.expected.json`, which `tests/nonlinear_verification.rs`
compares carcass with; any other element or mesh is stored as an entry of its
`mesh_study`.
"""

import fcntl
import importlib.util
import json
import math
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXPECTED = os.path.join(ROOT, "scripts", "calculix-contact.expected.json")

_spec = importlib.util.spec_from_file_location(
    "calculix_inflation", os.path.join(ROOT, "scripts", "calculix-inflation.py")
)
inflation = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(inflation)

ELEMENT = os.environ.get("ELEMENT", "C3D20R").upper()
# The face of the S8R wall that carries the pressure: CalculiX puts a shell's pressure
# on the face on the negative side of its normal, so "inner" orders the nodes with the
# normal out of the tire, "outer" into it (see the module doc).
PRESSURE_FACE = os.environ.get("PRESSURE_FACE", "inner")
N_MERIDIAN = int(os.environ.get("MERIDIAN", "24"))
N_AROUND = int(os.environ.get("AROUND", "30"))
# Fine elements over the first 18 degrees (the patch), 1 degree each at AROUND=30 and
# in proportion at other meshes (2 degrees at 15, half a degree at 60), then growing
# to the top.
FINE_DEGREES = 18.0
N_FINE = int(round(FINE_DEGREES * N_AROUND / 30.0))
CORE_HALF = inflation.CORE_HALF
SKIN_OUTER = inflation.SKIN_OUTER
TRANSVERSE = inflation.TRANSVERSE
# Penalty slope of the contact, psi per inch of overclosure: 110 psi of contact
# pressure overcloses by 5.5e-4 in.
PENALTY = 2.0e5
# Gap between the inflated tire and the road at the start of the road's travel.
START_GAP = 0.02


def angles():
    """Circumferential element edges from 0 to 180 degrees: N_FINE equal elements
    over the patch's FINE_DEGREES, then a geometric growth to the top."""
    fine = N_FINE
    size = FINE_DEGREES / fine
    edges = [size * k for k in range(fine + 1)]
    rest = N_AROUND - fine
    if rest < 1:
        sys.exit("AROUND must exceed the fine elements")
    # Growth ratio g with sum of size * g^k (k = 1..rest) = 180 - FINE_DEGREES, by
    # bisection.
    lo, hi = 1.0, 2.0
    for _ in range(200):
        g = 0.5 * (lo + hi)
        total = size * sum(g**k for k in range(1, rest + 1))
        lo, hi = (g, hi) if total < 180.0 - FINE_DEGREES else (lo, g)
    x = FINE_DEGREES
    for k in range(1, rest + 1):
        x += size * g**k
        edges.append(x)
    edges[-1] = 180.0
    return [math.radians(a) for a in edges]


def half_meridian(segs):
    """The meridian from the start bead to the crown, sampled at 2 N + 1 points
    (quadratic element nodes): positions (r, z) and unit tangents."""
    total = sum(s.length for s in segs)
    half = 0.5 * total
    n = 2 * N_MERIDIAN + 1
    return [inflation.sample(segs, half * i / (n - 1)) for i in range(n)]


class Deck:
    """A structured quadratic mesh of the wall: indices (i along the meridian,
    k around, l through the wall: the node levels `LEVELS` of the kind below), nodes
    where at most one index is odd. The kinds write their wall (`wall`), where its
    outer face is (`outer_point`) and how it is held on the cut planes (`supports` in
    the model, `step_supports` in the steps after `first_steps`); the road, the
    contact and the steps are common."""

    LEVELS = [0.0]
    TREAD_FACE = "S2"

    def __init__(self, spec, pressure, travels, plate_x):
        self.levels = self.LEVELS
        self.meridian = half_meridian(inflation.chain(spec))
        edges = angles()
        self.theta = []
        for a, b in zip(edges, edges[1:]):
            self.theta += [a, 0.5 * (a + b)]
        self.theta.append(edges[-1])
        self.ni, self.nk, self.nl = len(self.meridian), len(self.theta), len(self.levels)
        self.ids = {}
        self.xyz = {}
        for i, ((r, z), t) in enumerate(self.meridian):
            nrm = (t[1], -t[0])
            for k, th in enumerate(self.theta):
                for l, h in enumerate(self.levels):
                    if (i % 2) + (k % 2) + (l % 2) > 1:
                        continue
                    rr, zz = r + h * nrm[0], z + h * nrm[1]
                    nid = len(self.ids) + 1
                    self.ids[(i, k, l)] = nid
                    self.xyz[nid] = (rr * math.cos(th), rr * math.sin(th), zz)
        self.spec = spec
        self.pressure = pressure
        self.travels = travels
        self.plate_x = plate_x
        abd = spec["laminate"][0]["abd"]
        self.core, self.skin = inflation.wall_layers(abd, CORE_HALF, SKIN_OUTER)
        # The road's slab: its face 1 (nodes 1-4) on x = plate_x facing the tire.
        ys = [-0.5 + 9.5 * q / 12 for q in range(13)]
        zs = [-6.0 + 6.5 * q / 10 for q in range(11)]
        pid = {}
        self.plate_nodes = {}
        for a, x in enumerate([plate_x, plate_x + 0.5]):
            for b, y in enumerate(ys):
                for c, z in enumerate(zs):
                    pid[(a, b, c)] = len(self.ids) + 1 + len(pid)
                    self.plate_nodes[pid[(a, b, c)]] = (x, y, z)
        self.plate_bricks = []
        for b in range(len(ys) - 1):
            for c in range(len(zs) - 1):
                quad = [(b, c), (b + 1, c), (b + 1, c + 1), (b, c + 1)]
                self.plate_bricks.append([pid[(0, *q)] for q in quad] + [pid[(1, *q)] for q in quad])

    def text(self):
        out = ["*HEADING", "carcass cross-check: Brewer tire on a flat road (quarter)", "*NODE"]
        for nid, (x, y, z) in self.xyz.items():
            out.append(f"{nid}, {x:.12e}, {y:.12e}, {z:.12e}")
        # The wall: its elements, sections and pressure loads; self.outer_faces is
        # then (element, the 8 nodes of the face whose outer side meets the road).
        self.outer_faces = []
        wall, pressure_loads = self.wall()
        out += wall
        eid = self.n_wall
        # The road: a slab of C3D8 bricks, every node prescribed.
        plate_faces = []
        if self.travels:
            out.append("*NODE")
            out += [f"{m}, {x:.12e}, {y:.12e}, {z:.12e}" for m, (x, y, z) in self.plate_nodes.items()]
            out.append("*ELEMENT, TYPE=C3D8, ELSET=PLATE")
            for conn in self.plate_bricks:
                eid += 1
                out.append(f"{eid}, " + ", ".join(str(m) for m in conn))
                plate_faces.append(eid)
        if self.travels:
            plate_ids = list(self.plate_nodes)
            out.append("*NSET, NSET=PLATE")
            for q in range(0, len(plate_ids), 12):
                out.append(", ".join(str(m) for m in plate_ids[q : q + 12]))
        # Node sets of the cut planes, the beads and the outer face.
        sets = {"SYM_Y": [], "SYM_Z": [], "BEAD": [], "OUTER": [], "CROWN": []}
        last_k = self.nk - 1
        for (i, k, l), nid in self.ids.items():
            if k in (0, last_k):
                sets["SYM_Y"].append(nid)
            if i == self.ni - 1:
                sets["SYM_Z"].append(nid)
            if i == 0 and l == self.nl // 2:
                sets["BEAD"].append(nid)
            if l == self.nl - 1:
                sets["OUTER"].append(nid)
            if i == self.ni - 1 and k == 0 and l == self.nl // 2:
                sets["CROWN"].append(nid)
        for name, ids in sets.items():
            out.append(f"*NSET, NSET={name}")
            for q in range(0, len(ids), 12):
                out.append(", ".join(str(m) for m in ids[q : q + 12]))
        # Materials: each layer orthotropic in (meridian, hoop, normal) axes.
        for name, q in (("CORE", self.core), ("SKIN", self.skin)):
            q11, q22, q12, q66 = q
            out += [
                f"*MATERIAL, NAME={name}",
                "*ELASTIC, TYPE=ORTHO",
                f"{q11:.10e}, {q12:.10e}, {q22:.10e}, 0.0, 0.0, {TRANSVERSE:.10e}, {q66:.10e}, {TRANSVERSE:.10e},",
                f"{TRANSVERSE:.10e}",
            ]
        out += ["*MATERIAL, NAME=ROAD", "*ELASTIC", "3.0e7, 0.3"]
        out += self.sections()
        if self.travels:
            out.append("*SOLID SECTION, ELSET=PLATE, MATERIAL=ROAD")
            out += self.contact(plate_faces)
        out.append("*BOUNDARY")
        out += self.supports()
        out.append("BEAD, 1, 3")
        if self.travels:
            out.append("PLATE, 1, 3")
        out += self.first_steps()
        out += [
            "*STEP, NLGEOM, INC=1000",
            "*STATIC",
            "0.25, 1.0, 1e-6, 0.5",
        ]
        out += self.step_supports()
        out.append("*DLOAD")
        out += pressure_loads
        out += self.outputs()
        out.append("*END STEP")
        for travel in self.travels:
            out += [
                "*STEP, NLGEOM, INC=1000",
                "*STATIC",
                "0.1, 1.0, 1e-7, 0.25",
                "*BOUNDARY",
                f"PLATE, 1, 1, {-travel:.12e}",
            ]
            out += self.outputs()
            out.append("*END STEP")
        return "\n".join(out) + "\n"

    def first_steps(self):
        return []

    def step_supports(self):
        return []

    def orientation(self, e, c):
        """The material axes of meridian element e, circumferential element c: x'
        along the meridian, y' around the axis, at the element's centre."""
        (_, t) = self.meridian[2 * e + 1]
        th = self.theta[2 * c + 1]
        a = (t[0] * math.cos(th), t[0] * math.sin(th), t[1])
        b = (-math.sin(th), math.cos(th), 0.0)
        return [f"*ORIENTATION, NAME=O{e}_{c}", ", ".join(f"{v:.12e}" for v in a + b)]

    def contact(self, plate_faces):
        """The wall's outer face (face 2 of the outer layer's bricks, or of the
        shells: their positive side, face 2 of the bricks CalculiX expands them into) near the road
        against the plate's face 1, frictionless, by face-to-face penalty."""
        reach = [
            eid
            for eid, face in self.outer_faces
            if max(self.xyz[m][0] for m in face[:4]) > self.plate_x - 3.0
        ]
        out = ["*SURFACE, NAME=TREAD, TYPE=ELEMENT"]
        out += [f"{eid}, {self.TREAD_FACE}" for eid in reach]
        out.append("*SURFACE, NAME=ROAD, TYPE=ELEMENT")
        out += [f"{eid}, S1" for eid in plate_faces]
        return out + [
            "*SURFACE INTERACTION, NAME=FRICTIONLESS",
            "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
            f"{PENALTY:.6e}",
            "*CONTACT PAIR, INTERACTION=FRICTIONLESS, TYPE=SURFACE TO SURFACE",
            "TREAD, ROAD",
        ]

    def outputs(self):
        plate = ["*NODE PRINT, NSET=PLATE, TOTALS=ONLY", "RF"] if self.travels else []
        return plate + [
            "*NODE PRINT, NSET=OUTER",
            "U",
            "*NODE PRINT, NSET=CROWN",
            "U",
        ]


class SolidDeck(Deck):
    """C3D20R bricks, four through the wall (skin, core, core, skin)."""

    LEVELS = [
        -SKIN_OUTER,
        -(SKIN_OUTER + CORE_HALF) / 2,
        -CORE_HALF,
        -CORE_HALF / 2,
        0.0,
        CORE_HALF / 2,
        CORE_HALF,
        (CORE_HALF + SKIN_OUTER) / 2,
        SKIN_OUTER,
    ]

    def brick(self, e, c, layer):
        """C3D20R connectivity of meridian element e, circumferential element c,
        wall layer `layer`: local (xi, eta, zeta) = (around, along, outward), which
        is right-handed."""
        i0, k0, l0 = 2 * e, 2 * c, 2 * layer
        n = lambda di, dk, dl: self.ids[(i0 + di, k0 + dk, l0 + dl)]
        # Corners in (k, i): (0,0), (2,0), (2,2), (0,2) at the inner then outer level.
        corners = [(0, 0), (2, 0), (2, 2), (0, 2)]
        bottom = [n(di, dk, 0) for dk, di in corners]
        top = [n(di, dk, 2) for dk, di in corners]
        mids = [(1, 0), (2, 1), (1, 2), (0, 1)]
        bottom_mid = [n(di, dk, 0) for dk, di in mids]
        top_mid = [n(di, dk, 2) for dk, di in mids]
        vertical = [n(di, dk, 1) for dk, di in corners]
        return bottom + top + bottom_mid + top_mid + vertical

    def jacobian_sign(self, conn):
        p = [self.xyz[m] for m in conn[:8]]
        sub = lambda a, b: [a[q] - b[q] for q in range(3)]
        a, b, c = sub(p[1], p[0]), sub(p[3], p[0]), sub(p[4], p[0])
        return (
            a[0] * (b[1] * c[2] - b[2] * c[1])
            - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0])
        )

    def wall(self):
        n_elem_m, n_elem_c = (self.ni - 1) // 2, (self.nk - 1) // 2
        elements, eid = [], 0
        pressure_faces, self.columns = [], {}
        for e in range(n_elem_m):
            for c in range(n_elem_c):
                for layer in range(4):
                    eid += 1
                    conn = self.brick(e, c, layer)
                    if eid == 1 and self.jacobian_sign(conn) <= 0:
                        sys.exit("left-handed brick: check the ordering")
                    elements.append((eid, conn))
                    self.columns.setdefault((e, c, "CORE" if layer in (1, 2) else "SKIN"), []).append(eid)
                    if layer == 2:
                        pressure_faces.append(eid)
                    if layer == 3:
                        self.outer_faces.append((eid, conn[4:8] + conn[12:16]))
        self.n_wall = eid
        out = ["*ELEMENT, TYPE=C3D20R, ELSET=WALL"]
        for eid, conn in elements:
            out.append(f"{eid}, " + ", ".join(str(m) for m in conn[:15]) + ",")
            out.append(", ".join(str(m) for m in conn[15:]))
        # The pressure on the mid-surface: the inner face of the bricks just outside it.
        return out, [f"{eid}, P1, {self.pressure:.12e}" for eid in pressure_faces]

    def sections(self):
        out = []
        for (e, c, name), ids in self.columns.items():
            out.append(f"*ELSET, ELSET=E{e}_{c}_{name}")
            out.append(", ".join(str(m) for m in ids))
            out += self.orientation(e, c)
            out.append(f"*SOLID SECTION, ELSET=E{e}_{c}_{name}, MATERIAL={name}, ORIENTATION=O{e}_{c}")
        return out

    def supports(self):
        return ["SYM_Y, 2, 2", "SYM_Z, 3, 3"]

    def outer_point(self, pts, s, t):
        """The outer face is a face of the bricks: its nodes' quadratic
        interpolation."""
        n = shape(s, t)
        return [sum(n[q] * pts[q][c] for q in range(8)) for c in range(3)]


class ShellDeck(Deck):
    """S8R shells on the mid-surface, each a composite of the three layers (skin,
    core, skin) with the spec's A and D (see the module doc)."""

    def __init__(self, spec, pressure, travels, plate_x):
        super().__init__(spec, pressure, travels, plate_x)
        self.expanded = None
        if PRESSURE_FACE not in ("inner", "outer"):
            sys.exit("PRESSURE_FACE must be inner or outer")
        # +1: the shells' normal points out of the tire, their face 1 (negative
        # side) is the inner face; -1: the reverse, face 1 is the outer face.
        self.side = 1.0 if PRESSURE_FACE == "inner" else -1.0
        self.TREAD_FACE = "S2" if self.side > 0 else "S1"
        # The layers' sums by CalculiX's rule, two Gauss points across each layer,
        # against the spec's A and D (B dropped).
        abd = spec["laminate"][0]["abd"]
        layers = [(-SKIN_OUTER, -CORE_HALF, self.skin), (-CORE_HALF, CORE_HALF, self.core), (CORE_HALF, SKIN_OUTER, self.skin)]
        a_sum, b_sum, d_sum = [0.0] * 4, [0.0] * 4, [0.0] * 4
        for lo, hi, q in layers:
            for g in (-1.0, 1.0):
                z = 0.5 * (lo + hi) + 0.5 * (hi - lo) * g / math.sqrt(3.0)
                for m in range(4):
                    a_sum[m] += q[m] * 0.5 * (hi - lo)
                    b_sum[m] += q[m] * 0.5 * (hi - lo) * z
                    d_sum[m] += q[m] * 0.5 * (hi - lo) * z * z
        for m, (i, j) in enumerate([(0, 0), (1, 1), (0, 1), (2, 2)]):
            assert abs(a_sum[m] - abd[i][j]) < 1e-9 * abd[0][0], "A of the composite"
            assert abs(d_sum[m] - abd[i + 3][j + 3]) < 1e-9 * abd[4][4], "D of the composite"
            assert abs(b_sum[m]) < 1e-9 * abd[0][0] * SKIN_OUTER, "B of the composite"
        self.layers = layers

    def element(self, e, c):
        """S8R connectivity of meridian element e, circumferential element c: the
        corners (k, i) = (0,0), (2,0), (2,2), (0,2), then the mid-sides, so that the
        normal (around x along) points out of the tire; reversed (corners 1, 4, 3, 2)
        for the normal into it."""
        i0, k0 = 2 * e, 2 * c
        corners = [(0, 0), (2, 0), (2, 2), (0, 2)]
        mids = [(1, 0), (2, 1), (1, 2), (0, 1)]
        if self.side < 0:
            corners = [corners[0], corners[3], corners[2], corners[1]]
            mids = [mids[3], mids[2], mids[1], mids[0]]
        return [self.ids[(i0 + di, k0 + dk, 0)] for dk, di in corners + mids]

    def normal(self, i, k):
        """The exact outward normal of the mid-surface at node (i, k)."""
        (_, t), th = self.meridian[i], self.theta[k]
        return (t[1] * math.cos(th), t[1] * math.sin(th), -t[0])

    def area_ratio(self, e):
        """The mid-surface's area over that of the face which carries the pressure
        (the shell's face 1, where CalculiX applies it: the inner face, or the outer)
        for meridian element e, from the exact meridian."""
        segs = inflation.chain(self.spec)
        half = 0.5 * sum(q.length for q in segs)
        s0, s1 = half * (2 * e) / (self.ni - 1), half * (2 * e + 2) / (self.ni - 1)
        steps = 400
        pts = [inflation.sample(segs, s0 + (s1 - s0) * q / steps) for q in range(steps + 1)]

        def area(h):
            xs = [(r + h * t[1], z - h * t[0]) for (r, z), t in pts]
            return sum(
                0.5 * (a[0] + b[0]) * math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(xs, xs[1:])
            )

        return area(0.0) / area(-self.side * SKIN_OUTER)

    def wall(self):
        n_elem_m, n_elem_c = (self.ni - 1) // 2, (self.nk - 1) // 2
        # The nodes' normals are CalculiX's, from the elements' geometry (a
        # *NORMAL card for every node of every element crashes ccx 2.20 here).
        out, loads, eid = ["*ELEMENT, TYPE=S8R, ELSET=WALL"], [], 0
        for e in range(n_elem_m):
            ratio = self.area_ratio(e)
            for c in range(n_elem_c):
                eid += 1
                conn = self.element(e, c)
                out.append(f"{eid}, " + ", ".join(str(m) for m in conn))
                if eid == 1:
                    p = [self.xyz[m] for m in conn]
                    u = [p[1][q] - p[0][q] for q in range(3)]
                    v = [p[3][q] - p[0][q] for q in range(3)]
                    w = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
                    if self.side * sum(a * b for a, b in zip(w, self.normal(0, 0))) <= 0:
                        sys.exit("shell normal on the wrong side: check the ordering")
                self.outer_faces.append((eid, conn))
                # CalculiX puts a shell's pressure on its face 1 along the normal:
                # scaled by the area ratio, its force is the mid-surface's (in the
                # undeformed wall); on the outer face it pulls.
                loads.append(f"{eid}, P, {self.side * self.pressure * ratio:.12e}")
        self.n_wall = eid
        return out, loads

    def sections(self):
        out = []
        for e in range((self.ni - 1) // 2):
            for c in range((self.nk - 1) // 2):
                eid = e * ((self.nk - 1) // 2) + c + 1
                out += [f"*ELSET, ELSET=E{e}_{c}", str(eid)]
                out += self.orientation(e, c)
                out.append(f"*SHELL SECTION, COMPOSITE, ELSET=E{e}_{c}, ORIENTATION=O{e}_{c}")
                for lo, hi, q in self.layers:
                    out.append(f"{hi - lo:.12e}, , {'CORE' if q is self.core else 'SKIN'}")
        return out

    def supports(self):
        # The cut planes are held on the expanded nodes (see step_supports).
        return []

    def expand(self, out):
        """The nodes CalculiX expands each shell node into (face 1, middle, face 2;
        a mid-side node has no middle one), read from the .12d file of a run
        of the same model without analysis: the expansion numbers the new nodes in
        the model's order, so the run of the full deck numbers them alike (its own
        .12d is checked against this one)."""
        self.expanded = None
        text = self.text().split("*STEP")[0] + "*STEP\n*NO ANALYSIS\n*END STEP\n"
        with open(os.path.join(out, "expand.inp"), "w") as f:
            f.write(text)
        # ccx ends this run with an error code after writing the expansion.
        subprocess.run(["ccx", "-i", "expand"], cwd=out, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        self.expanded = expansion(os.path.join(out, "expand.12d"))
        if len(self.expanded) != len(self.ids):
            sys.exit(f"{out}/expand.12d: {len(self.expanded)} shell nodes expanded of {len(self.ids)}")

    def first_steps(self):
        """A step without load, in which CalculiX expands the shells, so that the
        next steps can hold the expanded nodes."""
        return ["*STEP", "*STATIC", "1.0, 1.0", "*END STEP"]

    def step_supports(self):
        """The cut planes hold the expanded nodes, inner, middle and outer: a shell
        node's translation held would hold only the mean of the inner and outer
        nodes (a hinge), and its rotations held are mean-rotation MPCs, with which
        the face-to-face contact does not converge. A bead node's face-1 and middle
        expanded nodes are already tied to it by the hinge (its MPCs), so only the
        face-2 one is held there."""
        if self.expanded is None:
            return []
        out = ["*BOUNDARY"]
        for (i, k, _), nid in self.ids.items():
            face1, middle, face2 = self.expanded[nid]
            held = [face2] if i == 0 else [m for m in (face1, middle, face2) if m]
            for m in held:
                if k in (0, self.nk - 1):
                    out.append(f"{m}, 2, 2")
                if i == self.ni - 1:
                    out.append(f"{m}, 3, 3")
        return out

    def outer_point(self, pts, s, t):
        """The outer face: the mid-surface's point moved out by the half-thickness
        along its normal (the wall's transverse stiffness keeps the thickness and
        the normal to well below the penalty's overclosure)."""
        n = shape(s, t)
        x = [sum(n[q] * pts[q][c] for q in range(8)) for c in range(3)]
        e = 1e-6
        ns, nt = shape(s + e, t), shape(s, t + e)
        xs = [(sum(ns[q] * pts[q][c] for q in range(8)) - x[c]) / e for c in range(3)]
        xt = [(sum(nt[q] * pts[q][c] for q in range(8)) - x[c]) / e for c in range(3)]
        w = (xs[1] * xt[2] - xs[2] * xt[1], xs[2] * xt[0] - xs[0] * xt[2], xs[0] * xt[1] - xs[1] * xt[0])
        norm = math.sqrt(sum(c * c for c in w))
        return [x[c] + self.side * SKIN_OUTER * w[c] / norm for c in range(3)]


def expansion(path):
    """Shell node -> its expanded nodes (on face 1, the middle or None, face 2) from
    a .12d file: each S8R is listed with its 8 nodes, then its C3D20R's 20 (corners
    1-4 on face 1, the negative side of the normal, 5-8 on face 2, mid-sides 9-12 on
    face 1, 13-16 on face 2, 17-20 the corners' middle)."""
    with open(path) as f:
        words = f.read().split()
    out, q = {}, 0
    while q < len(words):
        if words[q] == "ELEMENT" and "expanded" in words[q : q + 20]:
            at = words.index("nodes:", q) + 1
            nodes = [int(w) for w in words[at : at + 8]]
            at = words.index("topology:", at) + 1
            brick = [int(w) for w in words[at : at + 20]]
            for j, n in enumerate(nodes):
                if j < 4:
                    out[n] = (brick[j], brick[j + 16], brick[j + 4])
                else:
                    out[n] = (brick[j + 4], None, brick[j + 8])
            q = at + 20
        else:
            q += 1
    return out


def blocks(path):
    """Every block of the .dat file: (title, time, rows of numbers)."""
    out, cur = [], None
    with open(path) as f:
        for line in f:
            m = re.match(r"\s*(.+?) for set (\S+) and time\s+(\S+)", line)
            if m:
                cur = (m.group(1).strip(), m.group(2), float(m.group(3)), [])
                out.append(cur)
                continue
            nums = line.split()
            if cur is not None and nums:
                try:
                    cur[3].append([float(x) for x in nums])
                except ValueError:
                    pass
    return out


def step_ends(blocks_, title, nset):
    """The blocks of `title` for `nset` at the end of each step, in order: those at
    an integral time (the end of a step, whether the time printed is the step's or
    the total)."""
    found = [b for b in blocks_ if b[0].startswith(title) and b[1] == nset]
    return [b for b in found if b[2] >= 1.0 - 1e-9 and abs(b[2] - round(b[2])) < 1e-9]


# Serendipity quad shape functions on the face (s, t) in [-1, 1]^2, nodes in the
# order corners 1-4 then mid-edges 1-2, 2-3, 3-4, 4-1.
QUAD = [(-1, -1), (1, -1), (1, 1), (-1, 1)]


def shape(s, t):
    n = []
    for si, ti in QUAD:
        n.append(0.25 * (1 + s * si) * (1 + t * ti) * (s * si + t * ti - 1))
    for si, ti in [(0, -1), (1, 0), (0, 1), (-1, 0)]:
        if si == 0:
            n.append(0.5 * (1 - s * s) * (1 + t * ti))
        else:
            n.append(0.5 * (1 + s * si) * (1 - t * t))
    return n


def patch(deck, disp, road_x, tol, samples=12):
    """Contact region of the outer face: sampled points whose deformed x reaches the
    road less `tol`; its extent along y (the road's rolling direction) and z, and its
    area projected on the road (y, z), for the quarter; and the outer face's nodes
    (their points on it) that reach the road."""
    area, y_max, z_max, nodes = 0.0, 0.0, 0.0, set()
    h = 2.0 / samples
    local = QUAD + [(0, -1), (1, 0), (0, 1), (-1, 0)]
    for _, face in deck.outer_faces:
        pts = [[deck.xyz[m][q] + disp[m][q] for q in range(3)] for m in face]
        if max(p[0] for p in pts) < road_x - 0.5:
            continue
        for m, (s, t) in zip(face, local):
            if deck.outer_point(pts, s, t)[0] >= road_x - tol:
                nodes.add(m)
        for a in range(samples):
            for b in range(samples):
                s, t = -1 + h * (a + 0.5), -1 + h * (b + 0.5)
                x, y, z = deck.outer_point(pts, s, t)
                if x < road_x - tol:
                    continue
                e = 1e-6
                ps, pt = deck.outer_point(pts, s + e, t), deck.outer_point(pts, s, t + e)
                dy_s, dz_s = (ps[1] - y) / e, (ps[2] - z) / e
                dy_t, dz_t = (pt[1] - y) / e, (pt[2] - z) / e
                area += abs(dy_s * dz_t - dz_s * dy_t) * h * h
                y_max, z_max = max(y_max, y), max(z_max, abs(z))
    return {"area": area, "half_length": y_max, "half_width": z_max, "outer_nodes": len(nodes)}


def outer_radius(deck, disp):
    """The largest x of the deformed outer face at its nodes."""
    local = QUAD + [(0, -1), (1, 0), (0, 1), (-1, 0)]
    best = -math.inf
    for _, face in deck.outer_faces:
        pts = [[deck.xyz[m][q] + disp[m][q] for q in range(3)] for m in face]
        for s, t in local:
            best = max(best, deck.outer_point(pts, s, t)[0])
    return best


def run_ccx(name, text, out):
    path = os.path.join(out, name)
    if "--reuse" in sys.argv:
        # The results of an earlier run of the same deck, with its time.
        with open(path + ".inp") as f:
            if f.read() != text:
                sys.exit(f"--reuse: {path}.inp is not this deck")
        with open(path + ".seconds") as f:
            return blocks(path + ".dat"), float(f.read().split()[0])
    with open(path + ".inp", "w") as f:
        f.write(text)
    if "--write-only" in sys.argv or shutil.which("ccx") is None:
        return None, 0.0
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_STIFFNESS="1", CCX_NPROC_EQUATION_SOLVER="1")
    start, load = time.time(), os.getloadavg()[0]
    with open(path + ".log", "w") as log:
        subprocess.run(["ccx", "-i", name], cwd=out, check=True, stdout=log, stderr=subprocess.STDOUT, env=env)
    seconds = time.time() - start
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    # Wall and CPU seconds, and the 1-minute load average at the start and the end.
    with open(path + ".seconds", "w") as f:
        f.write(f"{seconds}\n{usage.ru_utime + usage.ru_stime}\n{load} {os.getloadavg()[0]}\n")
    return blocks(path + ".dat"), seconds


def extent(values):
    return max(values) - min(values) if values else 0.0


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def carcass_answers(spec, deflections, binary, tread_offset, grid):
    """carcass's nonlinear answers on the same ABD without B16, B26."""
    abd = spec["laminate"][0]["abd"]
    for i, j in [(0, 5), (1, 5), (2, 3), (2, 4)]:
        abd[i][j] = 0.0
        abd[j][i] = 0.0
    spec["grid"] = {"n_phi": grid[0], "n_xi": grid[1]}
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "brewer-uncoupled.json")
        with open(path, "w") as f:
            json.dump(spec, f)
        cmd = [
            binary,
            "load",
            path,
            "--model",
            "nonlinear",
            "--deflection",
            ",".join(str(d) for d in deflections),
            "--max-deflection",
            str(1.2 * max(deflections)),
            "--tread-offset",
            str(tread_offset),
            "--json",
        ]
        start = time.time()
        done = subprocess.run(cmd, check=True, capture_output=True, text=True)
        seconds = time.time() - start
    return json.loads(done.stdout), seconds, " ".join(["carcass"] + cmd[1:2] + ["<brewer without B16, B26>"] + cmd[3:])


def at_deflections(answers, targets):
    """Load, patch area and mean pressure moved from the deflections a run reached
    to `targets` (a few thousandths of an inch away) along the power law through the
    run's two answers, L = c d^n (and likewise the area)."""
    (a, b), out = answers[:2], []
    for d in targets:
        near = min((a, b), key=lambda r: abs(r["deflection"] - d))
        row = {"deflection": d}
        for k in ("load", "patch_area"):
            n = math.log(b[k] / a[k]) / math.log(b["deflection"] / a["deflection"])
            row[k] = near[k] * (d / near["deflection"]) ** n
        row["mean_pressure"] = row["load"] / row["patch_area"]
        out.append(row)
    return out


def table():
    """The mesh study as a Markdown table: every run's load, patch area and mean
    pressure at the reference run's deflections, the S8R runs also as the mean of
    their pressure on the inner face and on the outer."""
    with open(EXPECTED) as f:
        stored = json.load(f)
    targets = [r["deflection"] for r in stored["answers"]]
    runs = [("C3D20R", stored)] + [
        (r["elements"]["type"] + (" " + r["elements"]["pressure_face"] if "pressure_face" in r["elements"] else ""), r)
        for r in stored.get("mesh_study", [])
    ]
    rows = []
    for name, r in runs:
        e = r["elements"]
        mesh = f"{e['meridian']} x {e['around']}" + (f" x {e['through_wall']}" if e.get("type", "C3D20R") == "C3D20R" else "")
        rows.append((name, mesh, r["inflation"]["crown_growth"], at_deflections(r["answers"], targets), r))
    shells = {}
    for name, mesh, crown, answers, _ in rows:
        if name.startswith("S8R"):
            shells.setdefault(mesh, []).append((crown, answers))
    for mesh, pair in shells.items():
        if len(pair) == 2:
            (c1, a1), (c2, a2) = pair
            mean = []
            for x, y in zip(a1, a2):
                row = {k: 0.5 * (x[k] + y[k]) for k in ("deflection", "load", "patch_area")}
                row["mean_pressure"] = row["load"] / row["patch_area"]
                mean.append(row)
            rows.append(("S8R mean of the two", mesh, 0.5 * (c1 + c2), mean, None))
    axisymmetric = stored["inflation"]["axisymmetric_crown_growth"]
    print("| model | mesh | crown growth [in] | " + " | ".join(f"load, area, mean pressure at {d:.3f} in" for d in targets) + " | equations | CPU, wall [s] | load average |")
    print("|---|---|---|" + "---|" * len(targets) + "---|---|---|")
    for name, mesh, crown, answers, r in rows:
        cells = [f"{a['load']:.1f} lbf, {a['patch_area']:.2f} in^2, {a['mean_pressure']:.1f} psi" for a in answers]
        timing = f"{r.get('cpu_seconds', float('nan')):.0f}, {r['seconds']:.0f}" if r else ""
        eq = str(r["mesh"].get("equations", "")) if r else ""
        load = " to ".join(f"{x:.1f}" for x in r["load_average"]) if r and "load_average" in r else ""
        print(
            f"| {name} | {mesh} | {crown:.5f} ({100 * (crown / axisymmetric - 1):+.2f}%) | "
            + " | ".join(cells)
            + f" | {eq} | {timing} | {load} |"
        )


def main():
    if "--table" in sys.argv:
        table()
        return
    out = arg("--out", os.path.join(ROOT, "target", "calculix"))
    os.makedirs(out, exist_ok=True)
    deflections = [float(d) for d in arg("--deflections", "0.5,1").split(",")]
    with open(os.path.join(ROOT, "cases", "brewer-32x8.8.json")) as f:
        spec = json.load(f)
    pressure = spec["loads"]["pressure"]
    results = {
        "ccx": "CalculiX " + (subprocess.run(["ccx", "-v"], capture_output=True, text=True).stdout.strip().splitlines() or ["?"])[-1]
        if shutil.which("ccx")
        else None,
        "pressure": pressure,
        "elements": {"meridian": N_MERIDIAN, "around": N_AROUND, "through_wall": 4, "fine_degrees": FINE_DEGREES},
        "penalty": PENALTY,
    }

    # Inflation, then the road moved to each deflection, a step each. The road
    # starts START_GAP outside the inflated outer radius that the axisymmetric
    # CAX8 run found (crown growth plus the half-thickness); the inflated outer
    # radius this deck finds at the end of its first step sets the deflections
    # actually reached, at which carcass is then asked.
    with open(inflation.EXPECTED) as f:
        axisymmetric = json.load(f)["brewer"]["crown_growth"]
    crown_r = max(r for (r, _), _ in half_meridian(inflation.chain(spec)))
    plate_x = crown_r + axisymmetric + SKIN_OUTER + START_GAP
    travels = [START_GAP + d for d in deflections]
    kinds = {"C3D20R": SolidDeck, "S8R": ShellDeck}
    if ELEMENT not in kinds:
        sys.exit(f"ELEMENT must be one of {', '.join(kinds)}")
    deck = kinds[ELEMENT](spec, pressure, travels, plate_x)
    results["elements"]["type"] = ELEMENT
    if ELEMENT == "S8R" and shutil.which("ccx") and "--write-only" not in sys.argv:
        deck.expand(out)
    if ELEMENT == "S8R":
        results["elements"]["through_wall"] = 1
        results["elements"]["pressure_face"] = PRESSURE_FACE
        results["elements"]["layers"] = [[lo, hi] for lo, hi, _ in deck.layers]
    got, seconds = run_ccx("contact", deck.text(), out)
    if got is None:
        return
    if ELEMENT == "S8R" and expansion(os.path.join(out, "contact.12d")) != deck.expanded:
        sys.exit(f"{out}/contact.12d: the expansion is not the one the deck holds")
    steps = 1 + len(deflections)
    forces = step_ends(got, "total force", "PLATE")
    displacements = step_ends(got, "displacements", "OUTER")
    crowns = step_ends(got, "displacements", "CROWN")
    if len(forces) != steps or len(displacements) != steps:
        sys.exit(f"expected {steps} step ends, found {len(forces)}: see {out}/contact.dat")
    disp = {int(r[0]): r[1:4] for r in displacements[0][3]}
    free_x = outer_radius(deck, disp)
    results["inflation"] = {
        "crown_growth": crowns[0][3][0][1],
        "axisymmetric_crown_growth": axisymmetric,
        "outer_radius": free_x,
    }
    rows = []
    for s, travel in enumerate(travels):
        fx = forces[s + 1][3][0][0]
        disp = {int(r[0]): r[1:4] for r in displacements[s + 1][3]}
        road_x = plate_x - travel
        # Contact where the outer face reaches the road within the penalty's
        # overclosure under 1 psi (points just off the road carry nothing).
        p = patch(deck, disp, road_x, -1.0 / PENALTY)
        # The reactions hold the plate against the tire: the road load is their reverse.
        load = -4.0 * fx
        area = 4.0 * p["area"]
        rows.append(
            {
                "deflection": free_x - road_x,
                "load": load,
                "patch_length": 2.0 * p["half_length"],
                "patch_width": 2.0 * p["half_width"],
                "patch_area": area,
                "mean_pressure": load / area if area > 0 else None,
                "outer_nodes_in_contact": p["outer_nodes"],
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    if ELEMENT == "S8R":
        results["mesh"] = {"nodes": len(deck.xyz), "shells": len(deck.outer_faces)}
    else:
        results["mesh"] = {"nodes": len(deck.xyz), "bricks": 4 * len(deck.outer_faces)}
    with open(os.path.join(out, "contact.log")) as f:
        log = f.read().split()
    if "equations" in log:
        results["mesh"]["equations"] = int(log[log.index("equations") + 1])
    results["seconds"] = seconds
    with open(os.path.join(out, "contact.seconds")) as f:
        timing = f.read().split()
    if len(timing) == 4:
        results["cpu_seconds"] = float(timing[1])
        results["load_average"] = [float(timing[2]), float(timing[3])]
    results["answers"] = rows
    deflections = [r["deflection"] for r in rows]

    binary = arg("--carcass", os.path.join(ROOT, "target", "release", "carcass"))
    if os.path.exists(binary):
        answers, seconds, command = carcass_answers(
            json.loads(json.dumps(spec)), deflections, binary, SKIN_OUTER, (61, 180)
        )
        results["carcass"] = {
            "command": command,
            "grid": [61, 180],
            "seconds": seconds,
            "answers": [
                {
                    "deflection": a["deflection"],
                    "load": a["load"],
                    # The extent of the contact nodes' tributary cells, and of the
                    # nodes themselves (one cell less).
                    "patch_length": a["patch"]["length"],
                    "patch_width": a["patch"]["width"],
                    "node_length": extent([q["x"] for q in a["patch"]["pressure"]]),
                    "node_width": extent([q["y"] for q in a["patch"]["pressure"]]),
                    "patch_area": a["patch"]["area"],
                    "mean_pressure": a["patch"]["mean_pressure"],
                    "contact_nodes": a["patch"]["nodes"],
                    "max_strain": a["validity"]["max_strain"],
                }
                for a in answers
            ],
        }
    print(json.dumps(results, indent=2))
    if "--no-save" not in sys.argv:
        save(results)


def save(results):
    """The reference run (C3D20R, 24 x 30) writes the top-level figures, which the
    test reads; any other mesh or element is an entry of `mesh_study` (replacing one
    of the same element and mesh). Runs in parallel take turns on the file."""
    reference = results["elements"]["type"] == "C3D20R" and (N_MERIDIAN, N_AROUND) == (24, 30)
    os.makedirs(os.path.join(ROOT, "target"), exist_ok=True)
    with open(os.path.join(ROOT, "target", "calculix-contact.lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        with open(EXPECTED) as f:
            stored = json.load(f)
        study = stored.get("mesh_study", [])
        if reference:
            stored = dict(results, mesh_study=study)
        else:
            key = lambda r: (
                r["elements"]["type"],
                r["elements"].get("pressure_face", ""),
                r["elements"]["meridian"],
                r["elements"]["around"],
            )
            entry = {k: v for k, v in results.items() if k not in ("ccx", "pressure", "penalty", "carcass")}
            study = [r for r in study if key(r) != key(entry)] + [entry]
            stored["mesh_study"] = sorted(study, key=key)
        with open(EXPECTED, "w") as f:
            json.dump(stored, f, indent=2)
            f.write("\n")


if __name__ == "__main__":
    main()
