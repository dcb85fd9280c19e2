# expect: expected a mapping, found a list
- name: broken
- seed: 1
