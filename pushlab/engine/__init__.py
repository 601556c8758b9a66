"""The parallel map that searches and campaigns share: executors and trial logs."""
