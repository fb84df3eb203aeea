"""The lighting explorer: ``inei serve [SCENE|FOLDER]``, the lecture's equation in a browser.

The data flow, one module per step:

- :mod:`.protocol`: the messages a page may send, validated and bounded (:class:`.protocol.Bounds`);
- :mod:`.session`: one page's scene state (the scene file's description, edited), and what it
  renders: the local model re-shaded on cached visibility, the progressive integrators
  refined pass by pass, term views, split views, explained pixels and downloads;
- :mod:`.navigation`: camera orbit, pan and zoom, and lights dragged in the image;
- :mod:`.frames`: images as the bytes a page paints (8-bit RGB, heat maps, split views);
- :mod:`.app`: the Starlette application (pages, the WebSocket, the one render thread);
- :mod:`.server`: the address rules and uvicorn.

The page itself is plain HTML and JavaScript in ``static/`` (no build step).
"""
