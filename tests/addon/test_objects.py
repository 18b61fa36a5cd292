"""The object library (blender_addon/core/objects), with plain Python: meshes against closed forms.

Volumes: a lathe of n segments turns each profile point on a regular n-gon, so its volume is that of the
smooth solid times k(n) / pi, k(n) = (n / 2) sin(2 pi / n) (the n-gon's area over r^2): exact for
straight profiles. Curved profiles are sampled with a chord error below CHORD_M, which moves the radius
by at most that much: a relative volume error of at most 2 CHORD_M / r.
"""
import math
import pathlib
import random
import sys
import unittest
from unittest import mock

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

from blender_addon.core import objects  # noqa: E402
from blender_addon.core.objects import misc  # noqa: E402
from blender_addon.core.objects import CHORD_M, bounds, check_closed, generate, part_volume, signed_volume  # noqa: E402


def k(n):
    """Area of the regular n-gon inscribed in the unit circle."""
    return n / 2.0 * math.sin(2.0 * math.pi / n)


def simpson(f, a, b, n=2000):
    h = (b - a) / n
    return h / 3.0 * (f(a) + f(b) + sum((4 if i % 2 else 2) * f(a + i * h) for i in range(1, n)))


def lathe_volume(r, z0, z1, breaks=()):
    """pi * integral of r(z)^2, by Simpson's rule between the profile's corners."""
    pts = sorted({z0, z1, *breaks})
    return sum(simpson(lambda z: math.pi * r(z) ** 2, a, b) for a, b in zip(pts, pts[1:]))


def extent(mesh):
    lo, hi = bounds(mesh)
    return tuple(hi[i] - lo[i] for i in range(3))


def parts(mesh, name):
    return [p for p in mesh.parts if p[0] == name]


class EveryKindTest(unittest.TestCase):
    def test_closed_outward_in_the_object_frame_at_defaults_and_sampled(self):
        rng = random.Random(11)
        for kind in objects.KINDS:
            for params in [{}] + [objects.sample_params(kind, rng) for _ in range(4)]:
                with self.subTest(kind=kind, params=params):
                    mesh = generate(kind, seed=3, **params)
                    self.assertEqual(check_closed(mesh), [])
                    self.assertGreater(signed_volume(mesh), 0.0)
                    for name, first, count in mesh.parts:  # every shell on its own is outward
                        self.assertGreater(signed_volume(mesh, mesh.faces[first:first + count]), 0.0, name)
                    self.assertEqual(sum(c for _, _, c in mesh.parts), len(mesh.faces))
                    (x0, y0, z0), (x1, y1, _) = bounds(mesh)
                    self.assertAlmostEqual(z0, 0.0, places=12)
                    self.assertAlmostEqual(x0 + x1, 0.0, places=12)
                    self.assertAlmostEqual(y0 + y1, 0.0, places=12)
                    self.assertTrue(all(len(f) in (3, 4) for f in mesh.faces))
                    self.assertEqual(mesh.kind, kind)
                    self.assertEqual(set(mesh.params) - {"seed"} >= set(objects.KINDS[kind].params), True)

    def test_same_seed_same_mesh(self):
        for kind in objects.KINDS:
            params = objects.sample_params(kind, random.Random(5))
            a, b = generate(kind, seed=9, **params), generate(kind, seed=9, **params)
            self.assertEqual((a.vertices, a.faces), (b.vertices, b.faces), kind)

    def test_class_names_are_the_catalogues(self):
        path = REPO / "renderer" / "classes" / "sonar_classes.json"
        if not path.is_file():
            self.skipTest("renderer/classes/sonar_classes.json not there yet")
        import json
        names = {c["name"] for c in json.loads(path.read_text())["classes"]}
        self.assertLessEqual(set(objects.KINDS), names)

    def test_kinds_describe_themselves(self):
        for name, kind in objects.KINDS.items():
            self.assertEqual(kind.name, name)
            self.assertTrue(kind.label and kind.description and kind.source)
            self.assertTrue(0.0 < kind.reflectivity <= 1.0)
            self.assertIsInstance(kind.acoustic, dict)
            for p, spec in kind.params.items():
                if spec.sample is not None and spec.type in ("float", "int"):
                    self.assertTrue(spec.lo <= spec.sample[0] <= spec.sample[1] <= spec.hi, (name, p))
                generate(name, **{p: spec.default})  # the default passes its own check


class ClosedCheckTest(unittest.TestCase):
    """The watertight check must catch what breaks a mesh."""

    def test_flipped_face(self):
        mesh = generate("barrel")
        mesh.faces[10] = tuple(reversed(mesh.faces[10]))
        self.assertTrue(any("same direction" in p for p in check_closed(mesh)))

    def test_dropped_face(self):
        mesh = generate("tyre")
        del mesh.faces[5]
        self.assertTrue(any("one face only" in p for p in check_closed(mesh)))

    def test_degenerate_and_out_of_range_faces(self):
        mesh = generate("concrete_block")
        mesh.faces.append((0, 0, 1))
        self.assertTrue(check_closed(mesh))
        mesh = generate("concrete_block")
        mesh.faces.append((0, 1, 10 ** 6))
        self.assertTrue(check_closed(mesh))

    def test_inside_out_has_negative_volume(self):
        mesh = generate("mine_sphere", horns=0)
        v = signed_volume(mesh)
        mesh.faces = [tuple(reversed(f)) for f in mesh.faces]
        self.assertEqual(check_closed(mesh), [])  # consistently oriented, but inward:
        self.assertAlmostEqual(signed_volume(mesh), -v, places=12)


class LatheTest(unittest.TestCase):
    def test_straight_drum_is_a_cylinder_plus_hoops(self):
        m = generate("barrel")
        p = m.params
        r, h, t, w = p["diameter"] / 2, p["height"], p["hoop_height"], p["hoop_width"]
        exact = math.pi * r * r * h + p["hoops"] * math.pi * ((r + t) ** 2 - r * r) * w
        self.assertAlmostEqual(signed_volume(m), exact * k(p["segments"]) / math.pi, places=12)
        self.assertLess(r * (1 - math.cos(math.pi / p["segments"])), CHORD_M)  # the chord rule
        self.assertAlmostEqual(extent(m)[0], 2 * (r + t), places=12)
        self.assertAlmostEqual(extent(m)[2], h, places=12)

    def test_bulged_cask_is_its_lathe_integral(self):
        m = generate("barrel", bulge=0.15, hoops=3, diameter=0.5, height=0.8)
        p = m.params
        r0, h, t, w = 0.25, 0.8, p["hoop_height"], p["hoop_width"]
        hoops = [(h * (i + 1) / 4 - w / 2, h * (i + 1) / 4 + w / 2) for i in range(3)]

        def radius(z):
            u = 2 * z / h - 1
            return r0 * (1 + 0.15 * (1 - u * u)) + (t if any(a < z < b for a, b in hoops) else 0.0)
        exact = lathe_volume(radius, 0.0, h, [e for hp in hoops for e in hp])
        self.assertAlmostEqual(signed_volume(m) / (exact * k(p["segments"]) / math.pi), 1.0, delta=2 * CHORD_M / r0)
        # Widest at the middle hoop's edges (u = +-w / h), the profile's points nearest the bulge's top.
        self.assertAlmostEqual(extent(m)[0], 2 * (radius(0.4 + w / 2 - 1e-9)), places=6)

    def test_plain_tyre_is_an_elliptic_torus(self):
        m = generate("tyre")
        p = m.params
        rc, a, b = (0.632 + 0.406) / 4, (0.632 - 0.406) / 4, 0.205 / 2
        exact = 2 * math.pi ** 2 * rc * a * b  # Pappus; a == b: the torus 2 pi^2 R r^2
        facets = k(p["segments"]) / math.pi * k(p["section_segments"]) / math.pi
        self.assertAlmostEqual(signed_volume(m), exact * facets, places=12)
        self.assertGreater(facets, 0.96)  # 28 x 16 segments
        self.assertEqual(tuple(round(e, 12) for e in extent(m)), (0.632, 0.632, 0.205))

    def test_round_torus_and_tread_blocks(self):
        m = generate("tyre", outer_diameter=0.6, rim_diameter=0.3, width=0.15, tread_blocks=30)
        p = m.params
        torus = 2 * math.pi ** 2 * 0.225 * 0.075 ** 2
        self.assertAlmostEqual(part_volume(m, "tyre"),
                               torus * k(p["segments"]) / math.pi * k(p["section_segments"]) / math.pi, places=12)
        self.assertEqual(len(parts(m, "tread_block")), 30)
        self.assertAlmostEqual(extent(m)[0], 0.6 + 2 * p["tread_depth"], delta=0.6 * (1 - math.cos(math.pi / 30)))

    def test_pipe_is_annulus_times_length(self):
        m = generate("pipe")
        ro, ri, n = 0.3239 / 2, 0.3239 / 2 - 0.0095, m.params["segments"]
        self.assertAlmostEqual(signed_volume(m), k(n) * (ro ** 2 - ri ** 2) * 2.0, places=12)
        self.assertAlmostEqual(signed_volume(m) / (math.pi * (ro ** 2 - ri ** 2) * 2.0), 1, delta=1 - k(n) / math.pi)
        self.assertEqual(tuple(round(e, 12) for e in extent(m)), (2.0, 0.3239, 0.3239))

    def test_mine_cylinder_lathe_integral(self):
        m = generate("mine_cylinder", end_radius=0.0)
        self.assertAlmostEqual(signed_volume(m), k(m.params["segments"]) * 0.265 ** 2 * 2.0, places=12)
        m = generate("mine_cylinder")
        r, f, length = 0.265, 0.08, 2.0

        def radius(z):
            d = max(0.0, f - z, z - (length - f))
            return r - f + math.sqrt(max(0.0, f * f - d * d))
        exact = lathe_volume(radius, 0.0, length, [f, length - f])
        self.assertAlmostEqual(signed_volume(m) / (exact * k(m.params["segments"]) / math.pi), 1, delta=2 * CHORD_M / r)
        self.assertEqual(tuple(round(e, 12) for e in extent(m)), (2.0, 0.53, 0.53))

    def test_mine_sphere_uv_sphere_and_horns(self):
        m = generate("mine_sphere", horns=0)
        n, r = m.params["segments"], 0.5
        rings = n // 2
        z = [r - r * math.cos(math.pi * i / rings) for i in range(rings + 1)]
        rr = [r * math.sin(math.pi * i / rings) for i in range(rings + 1)]
        frusta = sum(math.pi / 3 * (z[i + 1] - z[i]) * (rr[i] ** 2 + rr[i] * rr[i + 1] + rr[i + 1] ** 2)
                     for i in range(rings))
        self.assertAlmostEqual(signed_volume(m), frusta * k(n) / math.pi, places=12)
        sphere = 4 / 3 * math.pi * r ** 3  # an inscribed polyhedron, holding the ball of radius r cos^2(pi/n)
        self.assertTrue(sphere * math.cos(math.pi / n) ** 6 < signed_volume(m) < sphere)
        m5 = generate("mine_sphere")
        self.assertEqual(len(parts(m5, "horn")), 5)
        rh = 0.025
        horn = k(objects.segments_for(rh)) * rh * rh * (0.1 * r + 0.1)
        self.assertAlmostEqual(signed_volume(m5), signed_volume(m) + 5 * horn, places=12)
        self.assertAlmostEqual(extent(m5)[2], 2 * r + 0.1, places=12)

    def test_bottle_lathe_integral(self):
        m = generate("bottle")
        r, rn, h, neck, sh = 0.038, 0.015, 0.30, 0.09, 0.05
        zb, zl = h - neck - sh, h - 0.015

        def radius(z):
            if z <= zb:
                return r
            if z < zb + sh:
                return rn + (r - rn) * (1 + math.cos(math.pi * (z - zb) / sh)) / 2
            return 1.15 * rn if z >= zl else rn
        exact = lathe_volume(radius, 0.0, h, [zb, zb + sh, zl])
        self.assertAlmostEqual(signed_volume(m) / (exact * k(m.params["segments"]) / math.pi), 1, delta=2 * CHORD_M / r)
        self.assertAlmostEqual(extent(m)[2], h, places=12)


class ChainRockBlockTest(unittest.TestCase):
    def test_chain_is_the_sum_of_its_links(self):
        m = generate("chain")
        d, n, steps = 0.038, m.params["segments"], m.params["bend_steps"]
        r, bend, straight = d / 2, 1.3 * d, 2.4 * d  # link 6 d x 3.6 d
        area = k(n) * r * r  # the wire's n-gon; bends: partial lathes of it, Pappus with n sin(pi/n) / pi
        link = area * (2 * straight + 2 * steps * math.sin(math.pi / steps) * bend)
        self.assertAlmostEqual(signed_volume(m), 12 * link, places=12)
        smooth = 12 * math.pi * r * r * (2 * straight + 2 * math.pi * bend)
        self.assertAlmostEqual(signed_volume(m) / smooth, 1, delta=1 - k(n) / math.pi + 2 * CHORD_M / bend)
        self.assertEqual(len(parts(m, "link")), 12)
        for name, first, count in m.parts:
            self.assertAlmostEqual(signed_volume(m, m.faces[first:first + count]), link, places=12)
        pitch = 4 * d  # neighbours touch: the inside length
        self.assertAlmostEqual(extent(m)[0], 11 * pitch + 6 * d, delta=(bend + r) * (1 - math.cos(math.pi / steps)))

    def test_rock_without_displacement_is_a_sphere_then_an_ellipsoid(self):
        m = generate("rock", roughness=0.0, flatness=1.0, elongation=1.0, diameter=1.0)
        v = signed_volume(m)
        sphere = 4 / 3 * math.pi * 0.125
        # Inscribed: between the ball inside every face's plane and the sphere.
        vs = m.vertices
        inner = min(abs(sum(n * c for n, c in zip(_normal(vs, f), vs[f[0]]))) for f in m.faces)
        self.assertTrue(4 / 3 * math.pi * inner ** 3 < v < sphere)
        self.assertLess(1 - v / sphere, 0.02)
        m2 = generate("rock", roughness=0.0, flatness=0.5, elongation=2.0, diameter=1.0)
        self.assertAlmostEqual(signed_volume(m2), v * 0.5 * 2.0, places=12)  # a linear map: its determinant
        self.assertEqual(len(m.faces), 20 * 4 ** m.params["subdivisions"])

    def test_rock_seeds(self):
        a, b, c = generate("rock", seed=1), generate("rock", seed=1), generate("rock", seed=2)
        self.assertEqual(a.vertices, b.vertices)
        self.assertNotEqual(a.vertices, c.vertices)
        # Radial displacement within +-roughness of the ellipsoid: extents between (1 -+ roughness) times its.
        base = extent(generate("rock", roughness=0.0))
        axes = (0.8 * 1.2, 0.8, 0.8 * 0.7)
        for e, e0, ax in zip(extent(c), base, axes):
            self.assertTrue((1 - 0.35) * e0 <= e <= (1 + 0.35) * ax, (e, e0, ax))

    def test_rock_is_star_shaped_within_the_roughness(self):
        # The generator's own frame (centred on the origin): vertex i is s_i times the ellipsoid's point of
        # the unit icosphere's vertex i, with 1 - rho <= s_i <= 1 + rho, so the surface is star-shaped.
        for params in ({}, {"roughness": 0.5, "facets": 40, "flatness": 0.4, "elongation": 1.6}):
            values = objects.resolve_params("rock", params)
            mesh = objects.KINDS["rock"].build(dict(values), 7)
            rho, ry = values["roughness"], values["diameter"] / 2
            axes = (ry * values["elongation"], ry, ry * values["flatness"])
            level = 4
            self.assertEqual(len(mesh.faces), 20 * 4 ** level)
            dirs, _ = misc.icosphere(level)
            for v, d in zip(mesh.vertices, dirs):
                u = [v[k] / axes[k] for k in range(3)]
                s = math.sqrt(sum(c * c for c in u))
                self.assertTrue(1 - rho - 1e-12 <= s <= 1 + rho + 1e-12, (params, s))
                for k in range(3):
                    self.assertAlmostEqual(u[k] / s, d[k], places=12)

    def test_rock_rests_on_a_flat_face(self):
        # Without lumps and grain the rock is the unit ball cut by its facet planes, scaled: the first plane,
        # -z at depth 0.85 rho, is its bottom face -- at least the vertices within the cap of the other
        # planes' shallowest reach lie on it, exactly, and nothing is lower.
        rho = 0.35
        with mock.patch.object(misc, "ROCK_LUMPS", 0.0), mock.patch.object(misc, "ROCK_GRAIN", 0.0):
            mesh = objects.KINDS["rock"].build(objects.resolve_params("rock", {}), 0)
        az = 0.4 * 0.7
        bottom = -(1 - 0.85 * rho) * az
        zs = [v[2] for v in mesh.vertices]
        self.assertGreaterEqual(min(zs), bottom - 1e-12)
        on = sum(1 for z in zs if abs(z - bottom) < 1e-12)
        # Vertices of the icosphere's cap below the plane: their share of the sphere is 0.85 rho / 2.
        cap = sum(1 for d in misc.icosphere(4)[0] if -d[2] > 1 - 0.85 * rho)
        self.assertAlmostEqual(cap / len(mesh.vertices), 0.85 * rho / 2, delta=0.01)
        self.assertGreater(on, cap / 4)  # other facets cut into the cap's edge, not its middle
        # The other planes: every cut vertex lies on a plane through the unit ball's interior, so it is
        # strictly inside the ellipsoid, and the rock has flat faces: s < 1 at a share of its vertices.
        inside = [sum((v[k] / a) ** 2 for k, a in enumerate((0.4 * 1.2, 0.4, az))) for v in mesh.vertices]
        self.assertTrue(all(r <= 1 + 1e-12 for r in inside))
        self.assertGreater(sum(1 for r in inside if r < 1 - 1e-9) / len(inside), 0.5)

    def test_rock_level(self):
        # Level 4 (edges about 1.1 r / 16) up to the radius where the chord rule's edge sqrt(8 c r) is shorter:
        # 1.1 r / 16 = sqrt(8 c r) at r = 8 c (16 / 1.1)^2 = 4.23 m; level 5 up to 4 times that.
        self.assertEqual(misc.rock_level(0.01), 4)
        self.assertEqual(misc.rock_level(4.2), 4)
        self.assertEqual(misc.rock_level(4.3), 5)
        self.assertEqual(misc.rock_level(16.9), 5)
        self.assertEqual(misc.rock_level(17.0), 6)
        self.assertEqual(generate("rock", diameter=10.0, elongation=1.0).params["subdivisions"], 5)  # r = 5 m

    def test_block_volume_and_box(self):
        m = generate("concrete_block", bevel=0.0)
        self.assertAlmostEqual(signed_volume(m), 1.2 * 0.6 * 0.6, places=12)
        self.assertEqual(len(m.faces), 6)
        m = generate("concrete_block")
        w, d, h, c = 1.2, 0.6, 0.6, 0.02
        core = (w - 2 * c) * (d - 2 * c) * (h - 2 * c)
        faces = 2 * c * ((d - 2 * c) * (h - 2 * c) + (w - 2 * c) * (h - 2 * c) + (w - 2 * c) * (d - 2 * c))
        edges = 4 * c * c / 2 * ((w - 2 * c) + (d - 2 * c) + (h - 2 * c))
        corners = 8 * c ** 3 / 6
        self.assertAlmostEqual(signed_volume(m), core + faces + edges + corners, places=12)
        self.assertEqual(tuple(round(e, 12) for e in extent(m)), (w, d, h))
        self.assertEqual(m.triangle_count, 6 * 2 + 12 * 2 + 8)

    def test_box_is_the_cuboid_of_its_sides(self):
        for w, d, h in ((0.6, 0.4, 0.4), (1.5, 0.15, 0.1), (0.02, 20.0, 3.0)):
            m = generate("box", width=w, depth=d, height=h)
            self.assertAlmostEqual(signed_volume(m), w * d * h, places=12)
            self.assertEqual(bounds(m), ((-w / 2, -d / 2, 0.0), (w / 2, d / 2, h)))
            self.assertEqual(sorted(m.vertices), sorted((sx * w / 2, sy * d / 2, z) for sx in (-1, 1)
                                                        for sy in (-1, 1) for z in (0.0, h)))
            self.assertEqual((len(m.faces), m.triangle_count), (6, 12))
        self.assertEqual(objects.KINDS["box"].reflectivity, 0.9)  # api.add_box's default


def _normal(vs, f):
    a, b, c = vs[f[0]], vs[f[1]], vs[f[2]]
    u = [b[i] - a[i] for i in range(3)]
    v = [c[i] - a[i] for i in range(3)]
    n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    s = math.sqrt(sum(x * x for x in n))
    return [x / s for x in n]


class HullTest(unittest.TestCase):
    @staticmethod
    def band(m, b, d, t):
        """Area of the shell's section: outer minus inner half-ellipse polygons of m chords."""
        return m / 2 * math.sin(math.pi / m) * (b * d - (b - t) * (d - t))

    def test_intact_wreck_is_prisms(self):
        w = generate("wreck", damage=0.0)
        p = w.params
        m, half, depth, t, f = p["segments"] // 2, 2.5, 2.5, 0.08, 0.15
        self.assertAlmostEqual(part_volume(w, "shell"), 6.0 * self.band(m, half, depth, t), places=9)
        siding = min(f, 0.6 / 2)
        count = int((6.0 - siding) // 0.6) + 1
        self.assertEqual(len(parts(w, "frame")), count)
        frame = siding * self.band(m, half - t / 2, depth - t / 2, t / 2 + f)
        self.assertAlmostEqual(part_volume(w, "frame"), count * frame, places=9)
        self.assertEqual(tuple(round(e, 12) for e in extent(w)), (6.0, 5.0, 2.5))

    def test_torn_wreck_has_lost_shell(self):
        intact = part_volume(generate("wreck", damage=0.0), "shell")
        a, b = generate("wreck", seed=1, damage=0.8), generate("wreck", seed=2, damage=0.8)
        self.assertLess(part_volume(a, "shell"), intact)
        self.assertNotEqual(a.vertices, b.vertices)
        self.assertLess(extent(a)[2], 2.5)

    def test_boat_lines(self):
        boat = generate("boat")
        p = boat.params
        self.assertAlmostEqual(extent(boat)[0], 4.5, places=12)
        self.assertAlmostEqual(extent(boat)[1], 1.6, places=12)
        self.assertAlmostEqual(extent(boat)[2], 0.65 + 0.12, places=12)  # keel amidships to the ends' sheer
        m, t = p["segments"] // 2, 0.02

        def area(x):  # the lines of docs/objects/README.md (hulls.boat_lines)
            u = 2 * x / 4.5
            z_top = 0.65 + 0.12 * u * u
            if u >= 0:
                b, zk = max(2 * t, 0.8 * math.sqrt(max(0.0, 1 - u * u))), 0.7 * 0.65 * u ** 3
            else:
                b, zk = 0.8 * (0.55 + 0.45 * (1 - u * u)), 0.25 * 0.65 * u * u
            return self.band(m, b, z_top - zk, t)
        exact = simpson(area, -2.25, 0.0) + simpson(area, 0.0, 2.25)
        # Linear lofting between stations 0.15 m apart: a few per cent where the bow closes (the sqrt).
        self.assertAlmostEqual(part_volume(boat, "hull") / exact, 1, delta=0.03)
        self.assertEqual(len(parts(boat, "thwart")), 3)


class AssemblyTest(unittest.TestCase):
    def test_cannon_lying(self):
        c = generate("cannon")
        rb = 0.22
        self.assertAlmostEqual(extent(c)[0], 2.7 + 0.75 * rb, places=12)  # cascabel knob to muzzle face
        self.assertAlmostEqual(extent(c)[2], 2 * rb, places=12)  # on the base ring
        n = c.params["segments"]
        span = extent(c)[1]  # the trunnions reach furthest across
        self.assertGreater(span, 2 * rb)
        tr = 0.117 / 2
        self.assertAlmostEqual(part_volume(c, "trunnions"), k(objects.segments_for(tr)) * tr * tr * span, places=12)
        barrel = part_volume(c, "barrel")
        self.assertTrue(k(n) * (0.13 ** 2 - tr ** 2) * 2.7 < barrel < k(n) * rb ** 2 * (2.7 + 0.75 * rb))
        self.assertAlmostEqual(barrel * 7200 / 1000, 1.7, delta=0.2)  # an iron 12-pounder weighs about 1.7 t

    def test_cannon_on_carriage(self):
        c = generate("cannon", mount="carriage")
        self.assertEqual(len(parts(c, "truck")), 4)
        self.assertEqual(len(parts(c, "cheek")), 4)
        self.assertEqual(len(parts(c, "axletree")), 2)
        self.assertAlmostEqual(extent(c)[2], 0.77 + 0.22, places=12)  # the axis 0.77 m up, plus the base ring

    def test_anchors(self):
        s = 1.2
        a = generate("anchor")
        for e, expect in zip(extent(a), (1.26 * s, 0.68 * s, 0.12 * s)):  # crown's back to ring, flukes, crown
            self.assertAlmostEqual(e, expect, places=12)
        self.assertAlmostEqual(signed_volume(a) * 7850, 370, delta=40)  # about 300 kg plus the ring
        adm = generate("anchor", style="admiralty")
        self.assertAlmostEqual(extent(adm)[1], s, places=12)  # the stock, as long as the shank
        self.assertEqual(len(parts(adm, "fluke")), 2)


class PlacementTest(unittest.TestCase):
    def rot(self, rx, ry, rz):  # R = Rz Ry Rx, written out
        cx, sx, cy, sy, cz, sz = (math.cos(rx), math.sin(rx), math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz))
        return [[cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
                [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx], [-sy, cy * sx, cy * cx]]

    def test_burial_sinks_a_share_of_the_height(self):
        box = generate("concrete_block", bevel=0.0)
        for burial in (0.0, 0.25, 1.0):
            placed = objects.place(box, burial=burial)
            self.assertAlmostEqual(bounds(placed)[0][2], -burial * 0.6, places=12)
            self.assertAlmostEqual(objects.placement(box, burial=burial)["offset_z"], -burial * 0.6, places=12)
        self.assertEqual(len(objects.place(box, burial=0.5).faces), len(box.faces))  # not cut

    def test_tilt_rests_on_the_seabed(self):
        box = generate("concrete_block", bevel=0.0)
        d, h = 0.6, 0.6  # the block's depth (y) and height
        rx = 0.3
        t = objects.placement(box, burial=0.5, tilt=(rx, 0.0), yaw=0.7)
        # Turned about x: the lowest corner is a base corner at -d/2 sin(rx); height d sin + h cos.
        height = d * math.sin(rx) + h * math.cos(rx)
        self.assertAlmostEqual(t["offset_z"], d / 2 * math.sin(rx) - 0.5 * height, places=12)
        r = self.rot(rx, 0.0, 0.7)
        for i in range(3):
            for j in range(3):
                self.assertAlmostEqual(t["matrix"][i][j], r[i][j], places=12)
        placed = objects.place(box, burial=0.5, tilt=(rx, 0.0), yaw=0.7)
        for p, q in zip(placed.vertices, box.vertices):
            expect = [sum(r[i][j] * q[j] for j in range(3)) + (t["offset_z"] if i == 2 else 0) for i in range(3)]
            for i in range(3):
                self.assertAlmostEqual(p[i], expect[i], places=12)
        self.assertEqual(t["rotation_euler"], (rx, 0.0, 0.7))
        self.assertAlmostEqual(signed_volume(placed), signed_volume(box), places=12)  # a rotation

    def test_bad_placement(self):
        box = generate("concrete_block")
        for kwargs, word in [({"burial": 1.5}, "burial"), ({"burial": "x"}, "burial"), ({"tilt": 0.1}, "tilt"),
                             ({"yaw": math.nan}, "yaw")]:
            with self.assertRaisesRegex(ValueError, word):
                objects.placement(box, **kwargs)

    def test_sample_placement_in_range(self):
        rng = random.Random(4)
        for kind in objects.KINDS:
            p = objects.sample_placement(kind, rng)
            lo, hi = objects.KINDS[kind].burial_range
            self.assertTrue(lo <= p["burial"] <= hi)


class ParametersTest(unittest.TestCase):
    def test_bad_parameters_are_named(self):
        cases = [
            (("barel",), {}, "unknown object kind 'barel'"),
            (("barrel",), {"diamter": 0.5}, "unknown parameter 'diamter'"),
            (("barrel",), {"diameter": 9.0}, "'diameter' = 9.0 is out of range"),
            (("barrel",), {"diameter": -1}, "'diameter'"),
            (("barrel",), {"hoops": 1.5}, "'hoops'.*whole number"),
            (("barrel",), {"height": "tall"}, "'height'.*number"),
            (("barrel",), {"height": math.inf}, "'height'"),
            (("barrel",), {"segments": 3}, "'segments'"),
            (("cannon",), {"mount": "wheels"}, "'mount'"),
            (("cannon",), {"bore": 0.25}, "'bore'"),
            (("tyre",), {"rim_diameter": 0.7}, "'rim_diameter'"),
            (("pipe",), {"wall": 0.2}, "'wall'"),
            (("concrete_block",), {"bevel": 0.4}, "'bevel'"),
        ]
        for args, kwargs, pattern in cases:
            with self.subTest(args=args, kwargs=kwargs):
                with self.assertRaisesRegex(ValueError, pattern):
                    generate(*args, **kwargs)
        with self.assertRaisesRegex(ValueError, "seed"):
            generate("rock", seed=1.5)

    def test_sampling_is_seeded_and_in_range(self):
        for kind, spec in objects.KINDS.items():
            a = objects.sample_params(kind, random.Random(2))
            self.assertEqual(a, objects.sample_params(kind, random.Random(2)))
            self.assertEqual(a, objects.sample_params(kind, 2))  # an int seed: a random.Random of it
            for p, value in a.items():
                s = spec.params[p]
                if s.type in ("float", "int"):
                    self.assertTrue(s.sample[0] <= value <= s.sample[1], (kind, p, value))
                else:
                    self.assertIn(value, s.sample)

    def test_numpy_generator(self):
        try:
            import numpy
        except ImportError:
            self.skipTest("no numpy")
        p = objects.sample_params("barrel", numpy.random.default_rng(1))
        self.assertEqual(p, objects.sample_params("barrel", numpy.random.default_rng(1)))
        generate("barrel", **p)

    def test_segments_follow_the_chord_rule(self):
        for r in (0.02, 0.1, 0.3, 1.0):
            n = objects.segments_for(r)
            self.assertEqual(n % 4, 0)
            if n > objects.mesh.MIN_SEGMENTS:
                self.assertLessEqual(r * (1 - math.cos(math.pi / n)), CHORD_M)
                self.assertGreater(r * (1 - math.cos(math.pi / (n - 4))), CHORD_M)
        self.assertEqual(generate("pipe", segments=64).params["segments"], 64)


if __name__ == "__main__":
    unittest.main()
