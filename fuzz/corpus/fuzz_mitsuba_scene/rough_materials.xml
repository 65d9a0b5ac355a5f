<scene version="3.0.0">
	<bsdf type="roughconductor" id="RoughGold">
		<string name="material" value="Au"/>
		<float name="alpha" value="0.2"/>
		<string name="distribution" value="ggx"/>
		<boolean name="sample_visible" value="true"/>
	</bsdf>
	<bsdf type="roughconductor" id="DefaultRough"/>
	<bsdf type="roughconductor" id="Aniso">
		<float name="alpha_u" value="0.1"/>
		<float name="alpha_v" value="0.3"/>
		<rgb name="eta" value="0.2, 0.9, 1.1"/>
		<rgb name="k" value="3.9, 2.4, 2.1"/>
	</bsdf>
	<bsdf type="plastic" id="Plastic">
		<rgb name="diffuse_reflectance" value="0.1, 0.2, 0.6"/>
		<float name="int_ior" value="1.5"/>
		<float name="ext_ior" value="1"/>
	</bsdf>
	<bsdf type="roughplastic" id="RoughPlastic">
		<string name="int_ior" value="polypropylene"/>
		<float name="alpha" value="0.3"/>
	</bsdf>
	<emitter type="constant">
		<rgb name="radiance" value="0.1, 0.2, 0.3"/>
	</emitter>
	<sensor type="perspective"/>
</scene>
