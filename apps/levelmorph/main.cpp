#include <cstdio>
int main() { std::puts("levelmorph"); return 0; }
