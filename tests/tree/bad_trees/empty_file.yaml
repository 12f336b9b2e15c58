# expect: empty_file.yaml:1:1: the file is empty
