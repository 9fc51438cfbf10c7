<?xml version="1.0" encoding="utf-8"?>
<!-- Ambient-occlusion scene with fine geometric detail: a relief tile (ridges, pits, 40 thin
     pillars; binary PLY, angle-weighted vertex normals) with a sphere and a cube standing on it.
     White diffuse everywhere and a constant environment of radiance 1, so Mitsuba 3's `direct`
     integrator computes mcverify's unbounded AO except where a vertex normal faces away from the
     camera (its one-sided BSDF is black there): see README.md next to this file. -->
<scene version="3.0.0">
    <default name="res" value="256"/>
    <default name="spp" value="64"/>
    <integrator type="direct"/>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world">
            <lookat origin="2.3, -2.6, 1.7" target="0, 0, 0.1" up="0, 0, 1"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="1, 1, 1"/>
    </bsdf>
    <shape type="ply">
        <string name="filename" value="greebles.ply"/>
        <transform name="to_world">
            <scale value="2"/>
        </transform>
        <ref id="white"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.6" y="0.5" z="0.45"/>
        <float name="radius" value="0.45"/>
        <ref id="white"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate z="1" angle="30"/>
            <translate x="-0.7" y="-0.4" z="0.26"/>
        </transform>
        <ref id="white"/>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="1"/>
    </emitter>
</scene>
