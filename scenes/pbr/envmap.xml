<?xml version="1.0" encoding="utf-8"?>
<!-- Meshes under an environment map with a small sun (importance sampling), a spherical area
     light: Spot with its texture, a rough aluminium teapot (no normals in the file: smooth
     normals computed), a diffuse slab (a cube). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="160"/>
    <integrator type="path">
        <integer name="max_depth" value="8"/>
        <integer name="rr_depth" value="5"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="smaller"/>
        <transform name="to_world">
            <lookat origin="0.3, 1.2, 4.2" target="0, 0.1, 0" up="0, 1, 0"/>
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

    <emitter type="envmap">
        <string name="filename" value="sky.exr"/>
        <float name="scale" value="1.0"/>
        <transform name="to_world">
            <rotate y="1" angle="30"/>
        </transform>
    </emitter>

    <shape type="cube" id="slab">
        <transform name="to_world">
            <scale x="2.5" y="0.05" z="2.5"/>
            <translate y="-0.8"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.45, 0.42, 0.4"/>
        </bsdf>
    </shape>
    <shape type="obj" id="spot">
        <string name="filename" value="../meshes/spot.obj"/>
        <transform name="to_world">
            <rotate y="1" angle="-30"/>
            <translate x="-0.85" y="-0.01"/>
        </transform>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="../meshes/spot_texture.png"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="obj" id="teapot">
        <string name="filename" value="../meshes/teapot.obj"/>
        <transform name="to_world">
            <scale value="0.3"/>
            <rotate y="1" angle="40"/>
            <translate x="0.9" y="-0.75" z="0.1"/>
        </transform>
        <bsdf type="roughconductor">
            <string name="material" value="Al"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.15"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="bulb">
        <point name="center" x="0.1" y="1.3" z="0.9"/>
        <float name="radius" value="0.12"/>
        <emitter type="area">
            <rgb name="radiance" value="40, 30, 18"/>
        </emitter>
    </shape>
</scene>
