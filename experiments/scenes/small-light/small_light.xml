<?xml version="1.0" encoding="utf-8"?>
<!-- A small, bright spherical light (radius 0.03, about 1e-4 sr seen from the floor), above the
     camera's view so that pixel errors measure the lighting estimators only, over a floor with a
     box and a ball: hemisphere sampling almost never finds the light, light-source
     sampling always does (lecture "Monte Carlo Integration II", slide 54, 100 spp comparison). -->
<scene version="3.0.0">
    <default name="res" value="256"/>
    <default name="spp" value="100"/>
    <integrator type="direct"/>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 1.6, 4.2" target="0, 0.35, 0" up="0, 1, 0"/>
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
    <bsdf type="twosided" id="floor">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.7, 0.65"/>
        </bsdf>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
            <scale value="3"/>
        </transform>
        <ref id="floor"/>
    </shape>
    <shape type="cube">
        <transform name="to_world">
            <scale x="0.35" y="0.45" z="0.35"/>
            <rotate y="1" angle="25"/>
            <translate x="-0.6" y="0.45" z="-0.2"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.2, 0.35, 0.7"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.6" y="0.4" z="0.3"/>
        <float name="radius" value="0.4"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.75, 0.3, 0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.2" y="2.6" z="0.6"/>
        <float name="radius" value="0.03"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="6000, 5500, 4800"/>
        </emitter>
    </shape>
</scene>
