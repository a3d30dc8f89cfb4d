"""Examples of what users bring to uvms-dyn: their own controllers, run from the CLI."""
