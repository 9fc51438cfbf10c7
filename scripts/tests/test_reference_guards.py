"""Guards of scripts/mitsuba_reference.py that need no Mitsuba: AO-scene detection and the
bounding-box containment check. Run: python3 -m pytest scripts/tests"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from mitsuba_reference import bbox_contains, is_ao_scene, shapes_outside  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def read(rel):
    with open(os.path.join(ROOT, rel), encoding="utf-8") as f:
        return f.read()


def test_containment():
    box = ([-1.0, -1.0, 0.0], [1.0, 1.0, 1.0])
    assert bbox_contains(box, ([-0.5, -0.5, 0.0], [0.5, 0.5, 1.0]))
    assert bbox_contains(box, box)
    # f32 round-off on the boundary is tolerated, a real overhang is not.
    assert bbox_contains(box, ([-1.0 - 1e-7, -1.0, 0.0], [1.0, 1.0, 1.0]))
    assert not bbox_contains(box, ([-3.0, -3.0, 0.0], [3.0, 3.0, 0.0]))
    assert not bbox_contains(box, ([0.0, 0.0, 0.0], [0.0, 0.0, 1.01]))
    # An empty box (Mitsuba's default min > max) is held by anything.
    assert bbox_contains(box, ([1.0, 1.0, 1.0], [-1.0, -1.0, -1.0]))


def test_shapes_outside_names_the_shape():
    # What Mitsuba 3.9 reports after merging two rectangles into a cube's mesh: the merged mesh's
    # box is the cube's, its vertices span the rectangles.
    scene = ([-1.22, -0.5, 0.0], [1.3, 0.5, 1.0])
    shapes = [
        ("sphere", ([-0.5, -0.5, 0.0], [0.5, 0.5, 1.0])),
        ("'+  + cube' (Mesh)", ([0.7, -0.3, 0.0], [1.3, 0.3, 0.6])),
        ("'+  + cube' (Mesh) vertices", ([-3.0, -3.0, 0.0], [3.0, 3.0, 6.0])),
    ]
    bad = shapes_outside(scene, shapes)
    assert [n for n, _ in bad] == ["'+  + cube' (Mesh) vertices"]
    assert shapes_outside(([-3.0, -3.0, 0.0], [3.0, 3.0, 6.0]), shapes) == []


def test_ao_scene_detection():
    assert is_ao_scene(read("experiments/scenes/ao-detail/ao_detail.xml"))[0]
    assert is_ao_scene(read("experiments/scenes/cornell-box/cornell_box_ao.xml"))[0]
    ok, why = is_ao_scene(read("experiments/scenes/cornell-box/cornell_box.xml"))
    assert not ok and why
    sky = '<emitter type="constant"><rgb name="radiance" value="1"/></emitter>'
    white = '<bsdf type="diffuse" id="w"><rgb name="reflectance" value="1, 1, 1"/></bsdf>'
    shape = '<shape type="sphere"><ref id="w"/></shape>'
    assert is_ao_scene(f'<scene><integrator type="direct"/>{white}{shape}{sky}</scene>')[0]
    # Not AO: a path tracer, a grey BSDF, a shape without a BSDF (Mitsuba's default is 0.5), a
    # second emitter, a sky of radiance 2.
    assert not is_ao_scene(f'<scene><integrator type="path"/>{white}{shape}{sky}</scene>')[0]
    grey = white.replace('"1, 1, 1"', '"0.5, 0.5, 0.5"')
    assert not is_ao_scene(f'<scene><integrator type="direct"/>{grey}{shape}{sky}</scene>')[0]
    bare = '<shape type="sphere"/>'
    ok, why = is_ao_scene(f'<scene><integrator type="direct"/>{white}{shape}{bare}{sky}</scene>')
    assert not ok and "#1 (sphere)" in why
    light = '<shape type="sphere"><ref id="w"/><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>'
    assert not is_ao_scene(f'<scene><integrator type="direct"/>{white}{light}{sky}</scene>')[0]
    assert not is_ao_scene(f'<scene><integrator type="direct"/>{white}{shape}{sky.replace("1", "2")}</scene>')[0]
