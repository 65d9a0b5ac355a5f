<scene version="3.0.0">
	<bsdf type="conductor" id="Mirror"/>
	<bsdf type="conductor" id="DimMirror">
		<rgb name="specular_reflectance" value="0.9, 0.8, 0.7"/>
	</bsdf>
	<bsdf type="conductor" id="Gold">
		<string name="material" value="Au"/>
	</bsdf>
	<bsdf type="conductor" id="Measured">
		<rgb name="eta" value="0.2, 1.5, 1"/>
		<rgb name="k" value="3, 0, 0"/>
	</bsdf>
	<bsdf type="twosided" id="TwoSidedMirror">
		<bsdf type="conductor">
			<string name="material" value="none"/>
		</bsdf>
	</bsdf>
	<bsdf type="diffuse" id="Grey">
		<spectrum name="reflectance" value="0.3"/>
	</bsdf>
	<bsdf type="diffuse" id="Default"/>
</scene>
