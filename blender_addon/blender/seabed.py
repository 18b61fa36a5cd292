"""Seabed planes with baked reflectivity textures (paper III, Fig. 6)."""
import os

import bmesh
import bpy
import numpy as np

from ..core import SonarError, textures_choice
from ..core.resources import textures_module
from . import materials, objects
from . import sonar as sonar_mod

TEXEL_KEY = "sonar_metres_per_texel"  # custom property of a seabed object: the metres per texel it got


def baked_image(name, codes, colorspace="sRGB"):
    """A packed PNG image of H x W (grey) or H x W x 3 8-bit codes (row 0 = top of the texture)."""
    height, width = codes.shape[:2]
    image = bpy.data.images.new(name, width, height, alpha=False)
    image.colorspace_settings.name = colorspace
    rgb = codes if codes.ndim == 3 else codes[:, :, None]
    rgba = np.empty((height, width, 4), np.float32)
    rgba[..., :3] = rgb[::-1] / np.float32(255.0)  # Blender's rows start at the bottom
    rgba[..., 3] = 1.0
    image.pixels.foreach_set(rgba.ravel())
    image.file_format = "PNG"
    image.pack()  # stored as PNG in the .blend; the glTF exporter copies those bytes
    return image


def seabed_scale(sonar):
    """The SeabedScale (core.textures_choice) of a sonar object at its current pose: its resolution cell
    where its boresight (local +X) meets the seabed z = 0."""
    matrix = sonar.matrix_world
    return textures_choice.SeabedScale.at_pose(sonar_mod.description(sonar), tuple(matrix.translation),
                                               tuple(matrix.col[0][:3]))


def generated_texture(texture, resolution, metres_per_texel, seed, scale=None, **spec_args):
    """(image, reflectivity map) of a generated seabed texture (Perlin presets scaled to `scale`, if given)."""
    tx = textures_module()
    spec = textures_choice.texture_spec(texture, scale=scale, **spec_args)
    reflectivity = tx.generate(spec, resolution, resolution, metres_per_texel, seed)
    return baked_image(f"seabed_{texture}_seed{seed}", tx.encode_srgb8(reflectivity)), reflectivity


def relief_texture(name, reflectivity, relief_m, metres_per_texel):
    """Normal map of the macro-texture: a height relief of std relief_m following the reflectivity noise."""
    tx = textures_module()
    normals = tx.relief_normals(tx.relief_from(reflectivity, relief_m), metres_per_texel)
    return baked_image(f"{name}_relief", tx.encode_normal8(normals), colorspace="Non-Color")


def photo_texture(path):
    """An image file used as it is (its red channel is the reflectivity)."""
    path = bpy.path.abspath(str(path))
    if not os.path.isfile(path):
        raise SonarError(f"{path}: no such photo")
    try:
        image = bpy.data.images.load(path, check_existing=True)
    except RuntimeError as error:
        raise SonarError(f"{path}: cannot read the photo ({error})") from None
    if image.size[0] == 0 or image.size[1] == 0 or not image.has_data:
        bpy.data.images.remove(image)
        raise SonarError(f"{path}: cannot read the photo (not an image Blender can decode)")
    image.pack()
    return image


def shipped_photo_texture(name):
    """A shipped photograph baked as its reflectivity map (textures.photos: mean and contrast of its own)."""
    tx = textures_module()
    return baked_image(f"seabed_photo_{name}", tx.encode_srgb8(tx.photos.photo_reflectivity(name)))


def _plane(name, size_x, size_y, tile_x, tile_y):
    """A size_x x size_y plane at z = 0, UVs repeating the texture every tile_x x tile_y metres."""
    mesh = bpy.data.meshes.new(name)
    hx, hy = size_x / 2, size_y / 2
    mesh.from_pydata([(-hx, -hy, 0.0), (hx, -hy, 0.0), (hx, hy, 0.0), (-hx, hy, 0.0)], [], [(0, 1, 2, 3)])
    uv = mesh.uv_layers.new(name="UVMap")
    for loop in mesh.loops:
        x, y, _ = mesh.vertices[loop.vertex_index].co
        uv.data[loop.index].uv = ((x + hx) / tile_x, (y + hy) / tile_y)
    mesh.update()
    return mesh


def add_seabed(collection, size=(10.0, 10.0), texture="gaussian", resolution=1024, metres_per_texel=None,
               seed=1, mean=0.5, std=0.2, correlation_length_m=0.05, octaves=3, persistence=0.5,
               photo_path="", relief_m=0.0, name="Seabed", sonar=None):
    """A textured seabed plane at z = 0 centred on the origin; returns the object.

    sonar: a sonar object; the texture is then scaled to its resolution cell where its boresight meets
    the seabed (at its current pose): metres per texel (or per photo pixel) and the Perlin presets'
    correlation lengths follow the rule of textures/README.md. Without it, metres_per_texel (default
    textures.sonar_scale.DEFAULT_TEXEL_M, DEFAULT_PHOTO_TEXEL_M for a photo) and the presets' fixed lengths.
    relief_m > 0 adds a macro-texture to a generated texture: a normal map of a height relief of that
    standard deviation (metres) following the same noise.
    """
    if texture not in textures_choice.TEXTURE_IDS:
        raise SonarError(f"unknown seabed texture {texture!r} ({', '.join(textures_choice.TEXTURE_IDS)})")
    photo = texture.startswith("photo_")
    if photo and relief_m > 0:
        raise SonarError("a relief (macro-texture) needs a generated texture, not a photo")
    if sonar is not None:
        bpy.context.view_layer.update()  # a sonar just added or moved by a script: its matrix_world follows
    scale = seabed_scale(sonar) if sonar is not None else None
    if metres_per_texel is None:
        metres_per_texel = (scale.metres_per_texel(texture) if scale is not None
                            else textures_choice.default_metres_per_texel(texture))
    if min(size) <= 0 or metres_per_texel <= 0 or resolution < 1:
        raise SonarError("the seabed size, resolution and metres per texel must be positive")
    relief = None
    if texture == "photo_file":
        image = photo_texture(photo_path)
    elif photo:
        image = shipped_photo_texture(textures_choice.shipped_photo(texture))
    else:
        try:
            image, reflectivity = generated_texture(texture, resolution, metres_per_texel, seed, scale, mean=mean,
                                                    std=std, correlation_length_m=correlation_length_m,
                                                    octaves=octaves, persistence=persistence)
        except ValueError as error:
            raise SonarError(f"seabed texture: {error}") from None
        if relief_m > 0:
            relief = relief_texture(image.name, reflectivity, relief_m, metres_per_texel)
    width, height = image.size
    mesh = _plane(name, size[0], size[1], width * metres_per_texel, height * metres_per_texel)
    obj = bpy.data.objects.new(name, mesh)
    obj[TEXEL_KEY] = metres_per_texel
    collection.objects.link(obj)
    materials.assign(obj, materials.acoustic_material(f"{name} ({texture})", 1.0, image, relief))
    return obj


def add_box(collection, name, size, location, rotation=(0.0, 0.0, 0.0), reflectivity=0.9, sonar_class=None):
    """A box of size (x, y, z) metres whose base centre is at `location`, with a constant reflectivity.

    sonar_class: its class for labelled datasets (e.g. "box", see objects.set_class); None: background."""
    sonar_class = objects.checked_class(sonar_class)
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    for v in bm.verts:
        v.co = (v.co.x * size[0], v.co.y * size[1], (v.co.z + 0.5) * size[2])
    bm.to_mesh(mesh)
    bm.free()
    obj = bpy.data.objects.new(name, mesh)
    objects.set_class(obj, sonar_class)
    obj.location = location
    obj.rotation_euler = rotation
    collection.objects.link(obj)
    materials.assign(obj, materials.acoustic_material(f"{name} material", reflectivity))
    return obj
