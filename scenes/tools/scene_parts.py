"""What the scene generators share: the lights and the chrome, floor and
colour materials of the cube-map and curved-reflector scenes."""

LIGHTS = '''[[light]]
type = "directional"
direction = [-0.3, -1.0, -0.6]
intensity = 0.8

[[light]]
type = "point"
position = [2.0, 3.0, 3.0]
intensity = 0.5

'''

MATERIALS = '''[materials.chrome]
diffuse = [0.03, 0.03, 0.03]
specular = [0.8, 0.8, 0.8]
shininess = 150.0
reflectance = [0.9, 0.9, 0.9]

[materials.floor]
texture = "textures/checker.png"
diffuse = [0.8, 0.8, 0.8]

[materials.red]
diffuse = [0.85, 0.15, 0.1]

[materials.orange]
diffuse = [0.9, 0.5, 0.1]

[materials.yellow]
diffuse = [0.9, 0.85, 0.15]

[materials.green]
diffuse = [0.15, 0.7, 0.25]

[materials.blue]
diffuse = [0.15, 0.3, 0.9]

[materials.violet]
diffuse = [0.55, 0.2, 0.8]

'''
