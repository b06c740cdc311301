<?xml version="1.0" encoding="utf-8"?>
<!-- Veach's multiple importance sampling scene: four rough metal plates (GGX, alpha 0.01 to
     0.3) reflect four spherical lights of decreasing size and increasing radiance, and a cube
     emitter (a triangle mesh) behind them. No diffuse receiver: its caustics through the
     plates would be fireflies that dominate any comparison. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="192"/>
    <integrator type="path">
        <integer name="max_depth" value="6"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="38"/>
        <transform name="to_world">
            <lookat origin="0, 2.0, 9" target="0, 0.6, 0" up="0, 1, 0"/>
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

    <shape type="rectangle" id="plate1">
        <transform name="to_world">
            <scale x="2.2" y="0.25" z="1"/><rotate x="1" angle="-79.3"/><translate y="-0.6" z="1.9"/>
        </transform>
        <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.01"/></bsdf>
    </shape>
    <shape type="rectangle" id="plate2">
        <transform name="to_world">
            <scale x="2.2" y="0.25" z="1"/><rotate x="1" angle="-76.0"/><translate y="-0.15" z="1.2"/>
        </transform>
        <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.05"/></bsdf>
    </shape>
    <shape type="rectangle" id="plate3">
        <transform name="to_world">
            <scale x="2.2" y="0.25" z="1"/><rotate x="1" angle="-72.6"/><translate y="0.35" z="0.5"/>
        </transform>
        <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.12"/></bsdf>
    </shape>
    <shape type="rectangle" id="plate4">
        <transform name="to_world">
            <scale x="2.2" y="0.25" z="1"/><rotate x="1" angle="-68.6"/><translate y="0.85" z="-0.2"/>
        </transform>
        <bsdf type="roughconductor"><string name="distribution" value="ggx"/><float name="alpha" value="0.3"/></bsdf>
    </shape>

    <shape type="sphere"><point name="center" x="-1.5" y="2.4" z="-1.5"/><float name="radius" value="0.4"/>
        <emitter type="area"><rgb name="radiance" value="1.5, 1.5, 1.5"/></emitter></shape>
    <shape type="sphere"><point name="center" x="-0.5" y="2.4" z="-1.5"/><float name="radius" value="0.15"/>
        <emitter type="area"><rgb name="radiance" value="10, 8, 4"/></emitter></shape>
    <shape type="sphere"><point name="center" x="0.5" y="2.4" z="-1.5"/><float name="radius" value="0.05"/>
        <emitter type="area"><rgb name="radiance" value="80, 120, 80"/></emitter></shape>
    <shape type="sphere"><point name="center" x="1.5" y="2.4" z="-1.5"/><float name="radius" value="0.015"/>
        <emitter type="area"><rgb name="radiance" value="400, 300, 900"/></emitter></shape>

    <shape type="cube" id="panel">
        <transform name="to_world">
            <scale x="0.4" y="0.2" z="0.05"/><translate x="0" y="3.4" z="-2.4"/>
        </transform>
        <emitter type="area"><rgb name="radiance" value="3, 3, 3"/></emitter>
    </shape>
</scene>
