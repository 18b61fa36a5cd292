"""Acoustic materials: reflectivity is the red channel of the base colour (paper II.A).

The value goes to the Principled BSDF's Base Color, which Blender's glTF
exporter writes as baseColorFactor (linear). A texture goes to the same
socket, exported as baseColorTexture: its pixels are sRGB codes, which the
renderer decodes to linear, as glTF says; textures baked by the add-on store
the sRGB code of the reflectivity asked for, so the renderer sees that value.
"""
import bpy

from .compat import use_nodes

TEXTURE_NODE = "Sonar reflectivity"
RELIEF_NODE = "Sonar relief"
RELIEF_MAP_NODE = "Sonar relief map"


def _principled(material):
    use_nodes(material)
    nodes = material.node_tree.nodes
    for node in nodes:
        if node.type == "BSDF_PRINCIPLED":
            return node
    bsdf = nodes.new("ShaderNodeBsdfPrincipled")
    output = next((n for n in nodes if n.type == "OUTPUT_MATERIAL"), None) or nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(bsdf.outputs[0], output.inputs["Surface"])
    return bsdf


def apply(material):
    """Writes material.sonar_acoustic into the node tree the glTF exporter reads."""
    settings = material.sonar_acoustic
    bsdf = _principled(material)
    tree = material.node_tree
    base = bsdf.inputs["Base Color"]
    r = settings.reflectivity
    textured = settings.use_texture and settings.image is not None
    base.default_value = (1.0, 1.0, 1.0, 1.0) if textured else (r, r, r, 1.0)
    material.diffuse_color = (r, r, r, 1.0)
    node = tree.nodes.get(TEXTURE_NODE)
    if textured:
        if node is None:
            node = tree.nodes.new("ShaderNodeTexImage")
            node.name = node.label = TEXTURE_NODE
            node.location = (bsdf.location.x - 320, bsdf.location.y)
        node.image = settings.image
        node.interpolation = "Linear"
        node.extension = "REPEAT"
        tree.links.new(node.outputs["Color"], base)
    elif node is not None:
        tree.nodes.remove(node)
    _apply_relief(tree, bsdf, settings.relief)


def _apply_relief(tree, bsdf, image):
    """A tangent-space normal map on the Principled BSDF's Normal: the exporter writes it as normalTexture."""
    node, normal_map = tree.nodes.get(RELIEF_NODE), tree.nodes.get(RELIEF_MAP_NODE)
    if image is None:
        for n in (node, normal_map):
            if n is not None:
                tree.nodes.remove(n)
        return
    if node is None:
        node = tree.nodes.new("ShaderNodeTexImage")
        node.name = node.label = RELIEF_NODE
        node.location = (bsdf.location.x - 520, bsdf.location.y - 300)
        normal_map = tree.nodes.new("ShaderNodeNormalMap")
        normal_map.name = normal_map.label = RELIEF_MAP_NODE
        normal_map.location = (bsdf.location.x - 220, bsdf.location.y - 300)
    node.image = image
    node.interpolation = "Linear"
    node.extension = "REPEAT"
    normal_map.space = "TANGENT"
    tree.links.new(node.outputs["Color"], normal_map.inputs["Color"])
    tree.links.new(normal_map.outputs["Normal"], bsdf.inputs["Normal"])


def on_edited(settings, _context):
    apply(settings.id_data)


def acoustic_material(name, reflectivity=0.5, image=None, relief=None):
    """A new material whose reflectivity is a value, or an image's red channel; relief: a normal map image."""
    material = bpy.data.materials.new(name)
    settings = material.sonar_acoustic
    settings.reflectivity = reflectivity
    settings.image = image
    settings.relief = relief
    settings.use_texture = image is not None
    apply(material)
    return material


def assign(obj, material):
    obj.data.materials.clear()
    obj.data.materials.append(material)
