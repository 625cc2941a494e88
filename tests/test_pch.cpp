// The precompiled headers of the test units (tests/CMakeLists.txt): this unit only makes them.
