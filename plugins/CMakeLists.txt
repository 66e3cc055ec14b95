# Every subfolder with a CMakeLists.txt is one target of its own.
ccgs_add_subfolders()
