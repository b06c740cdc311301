<?xml version="1.0" encoding="utf-8"?>
<!-- Every BSDF of the subset side by side: gold, rough copper, glass and a textured diffuse
     sphere, a thin glass pane, a checkerboard floor (two-sided); lit by an area rectangle, a
     point light and a dim constant sky. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="160"/>
    <integrator type="path">
        <integer name="max_depth" value="12"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <string name="fov_axis" value="x"/>
        <transform name="to_world">
            <lookat origin="0, 2.2, 7" target="0, 0.6, 0" up="0, 1, 0"/>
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

    <texture type="checkerboard" id="checks">
        <rgb name="color0" value="0.15, 0.15, 0.15"/>
        <rgb name="color1" value="0.75, 0.75, 0.7"/>
        <transform name="to_uv">
            <scale x="8" y="8"/>
        </transform>
    </texture>

    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <scale value="5"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="twosided">
            <bsdf type="diffuse">
                <ref name="reflectance" id="checks"/>
            </bsdf>
        </bsdf>
    </shape>

    <shape type="sphere" id="gold">
        <point name="center" x="-2.4" y="0.6" z="0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="conductor">
            <string name="material" value="Au"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="copper">
        <point name="center" x="-0.8" y="0.6" z="0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="roughconductor">
            <string name="material" value="Cu"/>
            <string name="distribution" value="ggx"/>
            <float name="alpha" value="0.2"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="glass">
        <point name="center" x="0.8" y="0.6" z="0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="dielectric">
            <float name="int_ior" value="1.5"/>
            <float name="ext_ior" value="1.0"/>
        </bsdf>
    </shape>
    <shape type="sphere" id="textured">
        <point name="center" x="2.4" y="0.6" z="0"/>
        <float name="radius" value="0.6"/>
        <bsdf type="diffuse">
            <texture type="bitmap" name="reflectance">
                <string name="filename" value="../meshes/spot_texture.png"/>
            </texture>
        </bsdf>
    </shape>
    <shape type="rectangle" id="pane">
        <transform name="to_world">
            <scale x="0.7" y="0.5" z="1"/>
            <rotate y="1" angle="25"/>
            <translate x="0" y="0.5" z="1.6"/>
        </transform>
        <bsdf type="thindielectric">
            <float name="int_ior" value="1.5"/>
        </bsdf>
    </shape>

    <shape type="rectangle" id="lamp">
        <transform name="to_world">
            <scale x="1.2" y="0.6" z="1"/>
            <rotate x="1" angle="90"/>
            <translate x="0.5" y="4" z="1"/>
        </transform>
        <emitter type="area">
            <rgb name="radiance" value="9, 8.5, 7.5"/>
        </emitter>
    </shape>
    <emitter type="point">
        <point name="position" x="-3" y="3" z="3"/>
        <rgb name="intensity" value="6, 6, 7"/>
    </emitter>
    <emitter type="constant">
        <rgb name="radiance" value="0.15, 0.18, 0.25"/>
    </emitter>
</scene>
