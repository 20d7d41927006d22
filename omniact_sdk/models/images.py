"""Images for vision models as ``data:`` URLs (base64 PNG or JPEG).

PNG is encoded with the standard library so a camera frame can go to a model
without OpenCV or Pillow; JPEG needs one of them (smaller requests).
"""

from __future__ import annotations

import base64
import struct
import zlib
from pathlib import Path
from typing import Any, Union

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".webp": "image/webp"}


def encode_png(image: Any) -> bytes:
    """An HxWx3 (or HxW) uint8 array as PNG bytes."""
    import numpy as np

    arr = np.ascontiguousarray(image)
    if arr.dtype != np.uint8:
        raise ValueError(f"image must be uint8, got {arr.dtype}")
    if arr.ndim == 2:
        color = 0
        channels = 1
    elif arr.ndim == 3 and arr.shape[2] in (3, 4):
        channels = arr.shape[2]
        color = 2 if channels == 3 else 6
    else:
        raise ValueError(f"image must be HxW, HxWx3 or HxWx4, got shape {arr.shape}")
    height, width = arr.shape[:2]
    # Filter type 0 (none) in front of every row.
    rows = arr.reshape(height, width * channels)
    raw = np.hstack([np.zeros((height, 1), dtype=np.uint8), rows]).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, color, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b"")


def encode_jpeg(image: Any, quality: int = 85) -> bytes:
    """JPEG bytes through OpenCV or Pillow, whichever is installed."""
    try:
        import cv2

        ok, buf = cv2.imencode(".jpg", image[:, :, ::-1], [int(cv2.IMWRITE_JPEG_QUALITY), quality])
        if ok:
            return bytes(buf)
    except ImportError:
        pass
    try:
        import io

        from PIL import Image

        out = io.BytesIO()
        Image.fromarray(image).save(out, format="JPEG", quality=quality)
        return out.getvalue()
    except ImportError:
        raise ImportError("JPEG encoding needs opencv-python-headless or Pillow; "
                          "use image_format='png' or install one of them") from None


def data_url(data: bytes, mime: str) -> str:
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


ImageLike = Union[str, Path, bytes, Any]


def image_data_url(image: ImageLike, *, image_format: str = "png") -> str:
    """A ``data:`` URL for a frame, an array, encoded bytes, a file path or an existing URL."""
    if isinstance(image, str) and image.startswith(("data:", "http://", "https://")):
        return image
    if isinstance(image, (str, Path)):
        p = Path(image)
        mime = _MIME.get(p.suffix.lower())
        if mime is None:
            raise ValueError(f"{p}: unknown image type (use .png, .jpg or .webp)")
        return data_url(p.read_bytes(), mime)
    if isinstance(image, (bytes, bytearray)):
        mime = "image/png" if bytes(image[:8]) == b"\x89PNG\r\n\x1a\n" else "image/jpeg"
        return data_url(bytes(image), mime)
    array = getattr(image, "image", image)  # a hal.camera.Frame or a bare array
    if image_format == "jpeg":
        return data_url(encode_jpeg(array), "image/jpeg")
    if image_format != "png":
        raise ValueError(f"image_format must be 'png' or 'jpeg', not {image_format!r}")
    return data_url(encode_png(array), "image/png")
