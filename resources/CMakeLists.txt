# resources/: see the folder's README in docs/architecture.md
