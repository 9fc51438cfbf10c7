<?xml version="1.0" encoding="utf-8"?>
<!-- Mitsuba 3 Cornell box (mi.cornell_box() geometry), direct integrator, box filter. -->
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
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0.99999994 0 0 0 0 -4.37113883e-08 1 -1 0 -1 -4.37113883e-08 0 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
        </bsdf>
    </shape>
    <!-- ceiling -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0.99999994 0 0 0 0 -4.37113883e-08 -1 1 0 1 -4.37113883e-08 0 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
        </bsdf>
    </shape>
    <!-- back -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="1 0 0 0 0 1 0 0 0 0 1 -1 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
        </bsdf>
    </shape>
    <!-- green-wall -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="-4.37113883e-08 0 -1 1 0 0.99999994 0 0 1 0 -4.37113883e-08 0 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.105421, 0.37798, 0.076425"/>
        </bsdf>
    </shape>
    <!-- red-wall -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="-4.37113883e-08 0 1 -1 0 0.99999994 0 0 -1 0 -4.37113883e-08 0 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.570068, 0.0430135, 0.0443706"/>
        </bsdf>
    </shape>
    <!-- small-box -->
    <shape type="cube">
        <transform name="to_world">
            <matrix value="0.28689146 0 -0.087711513 0.335000008 0 0.300000012 0 -0.699999988 0.087711513 0 0.28689146 0.379999995 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
        </bsdf>
    </shape>
    <!-- large-box -->
    <shape type="cube">
        <transform name="to_world">
            <matrix value="0.284909755 0 0.0939491391 -0.330000013 0 0.610000014 0 -0.400000006 -0.0939491391 0 0.284909755 -0.280000001 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
        </bsdf>
    </shape>
    <!-- light -->
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="0.229999989 0 0 0 0 -8.30516367e-09 -0.189999998 0.99000001 0 0.189999998 -8.30516367e-09 0.00999999978 0 0 0 1"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
        </bsdf>
        <emitter type="area">
            <rgb name="radiance" value="18.387, 13.9873, 6.75357"/>
        </emitter>
    </shape>
</scene>
