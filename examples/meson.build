# Built here against the in-tree library; tests/python/test_embed.py also
# builds it against the installed pkg-config file, as a user would.
executable('embed', 'embed.c', dependencies: libsnow_dep)
