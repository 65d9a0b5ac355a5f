<shape type="obj" id="Quad">
	<string name="filename" value="quad.obj"/>
	<ref id="Red"/>
</shape>
