# render/: the optional OSMesa renderer (PNG frames, videos through ffmpeg).
