<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba 3 Cornell box (mi.cornell_box() geometry), AO configuration: direct integrator + constant environment radiance 1, all BSDFs white (reflectance 1), light quad kept as plain geometry; pixel value == AO. -->
<scene version="3.0.0">
    <default name="res" value="256"/>
    <default name="spp" value="64"/>
    <integrator type="direct"/>
    <sensor type="perspective">
        <float name="fov" value="39.3077"/>
        <transform name="to_world">
            <lookat origin="0, 0, 3.9000001" target="0, 0, 2.90000015" up="0, 0.99999994, 0"/>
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
    <!-- floor -->
    <shape type="obj">
        <string name="filename" value="meshes/floor.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- ceiling -->
    <shape type="obj">
        <string name="filename" value="meshes/ceiling.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- back -->
    <shape type="obj">
        <string name="filename" value="meshes/back.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- green-wall -->
    <shape type="obj">
        <string name="filename" value="meshes/green-wall.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- red-wall -->
    <shape type="obj">
        <string name="filename" value="meshes/red-wall.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- small-box -->
    <shape type="obj">
        <string name="filename" value="meshes/small-box.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- large-box -->
    <shape type="obj">
        <string name="filename" value="meshes/large-box.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <!-- light -->
    <shape type="obj">
        <string name="filename" value="meshes/light.obj"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="1, 1, 1"/>
        </bsdf>
    </shape>
    <emitter type="constant">
        <rgb name="radiance" value="1, 1, 1"/>
    </emitter>
</scene>
