// Primitive spec parser: good specs build the same solid as the factories; every bad spec gives an
// lm::Error whose source is the spec and whose problem names the offending key.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "levelmorph/error.h"
#include "levelmorph/solid.h"

namespace lm {
namespace {

// Same solid: equal distances at random points. Tolerance 1e-12: both sides run the same arithmetic,
// except for the order of composing the placement (rounding only).
void expectSame(const Solid& a, const Solid& b) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int n = 0; n < 200; ++n) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    ASSERT_NEAR(a.distance(p), b.distance(p), 1e-12) << a.describe() << " vs " << b.describe();
  }
}

TEST(SolidSpec, GoodSpecs) {
  expectSame(parseSolidSpec("sphere:r=0.5"), Solid::sphere(0.5));
  expectSame(parseSolidSpec("box:size=0.8"), Solid::cube(0.8));
  expectSame(parseSolidSpec("box:size=0.8,0.4,0.2"), Solid::box({0.8, 0.4, 0.2}));
  expectSame(parseSolidSpec("cylinder:r=0.3,h=1"), Solid::cylinder(0.3, 1));
  expectSame(parseSolidSpec("cylinder:h=1,r=0.3"), Solid::cylinder(0.3, 1));  // any key order
  expectSame(parseSolidSpec("cone:r=0.5,h=1"), Solid::cone(0.5, 1));
  expectSame(parseSolidSpec("torus:R=0.4,r=0.1"), Solid::torus(0.4, 0.1));
  expectSame(parseSolidSpec("prism:side=0.5,h=1"), Solid::prism(0.5, 1));
  expectSame(parseSolidSpec("capsule:r=0.2,h=0.6"), Solid::capsule(0.2, 0.6));
  // Placement: scale, then rotation, then translation.
  expectSame(parseSolidSpec("box:size=0.8,0.4,0.2,at=0.1,0,0,rot=0,0,45,scale=2"),
             Solid::box({0.8, 0.4, 0.2}).scaled(2).rotatedDeg({0, 0, 45}).translated({0.1, 0, 0}));
  expectSame(parseSolidSpec("sphere:at=1,2,3,r=0.25"), Solid::sphere(0.25).translated({1, 2, 3}));
  expectSame(parseSolidSpec("cone:r=0.5,h=1,rot=90,0,0"), Solid::cone(0.5, 1).rotatedDeg({90, 0, 0}));
  // Lenient about spaces, a leading '+', exponents and the primitive name's case; keys are exact.
  expectSame(parseSolidSpec(" Sphere : r = 5e-1 "), Solid::sphere(0.5));
  expectSame(parseSolidSpec("box:size=+1, 2 ,3,at=-1,0,0"), Solid::box({1, 2, 3}).translated({-1, 0, 0}));
  EXPECT_EQ(parseSolidSpec("sphere:r=0.5").kind(), SolidKind::Sphere);  // no placement, no transform node
  EXPECT_EQ(parseSolidSpec("sphere:r=0.5,at=0,0,0,scale=1").kind(), SolidKind::Sphere);
}

TEST(SolidSpec, IsSolidSpec) {
  EXPECT_TRUE(isSolidSpec("sphere:r=0.5"));
  EXPECT_TRUE(isSolidSpec("torus:R=1,r=0.2"));
  EXPECT_TRUE(isSolidSpec("Box:size=1"));
  EXPECT_TRUE(isSolidSpec("capsule:"));  // a spec (with an error the parser will report)
  EXPECT_FALSE(isSolidSpec("sphere.stl"));
  EXPECT_FALSE(isSolidSpec("sphere"));
  EXPECT_FALSE(isSolidSpec("models/sphere:1.stl"));
  EXPECT_FALSE(isSolidSpec("C:\\models\\part.stl"));
  EXPECT_FALSE(isSolidSpec("mesh:part.stl"));
  EXPECT_TRUE(isSolidSpec("blob:r=1"));  // unknown, but a spec: parseSolidSpec names the primitive
  EXPECT_FALSE(isSolidSpec("models/blob:r=1.stl"));
  EXPECT_FALSE(isSolidSpec(":r=1"));
  EXPECT_FALSE(isSolidSpec(""));
}

struct Bad {
  std::string spec;
  std::string mention;  // text the problem must contain (the key, quoted, where there is one)
};

TEST(SolidSpec, BadSpecsNameTheKey) {
  const std::vector<Bad> bad = {
      {"blob:r=1", "'blob'"},                // unknown primitive
      {"sphere", "primitive"},               // no ':'
      {"sphere:q=1", "'q'"},                 // unknown key
      {"sphere:R=1", "'R'"},                 // keys are case-sensitive
      {"torus:R=1,r=0.1,side=2", "'side'"},  // a key of another primitive
      {"sphere:", "'r'"},                    // missing required key
      {"cylinder:r=1", "'h'"},
      {"torus:r=0.1", "'R'"},
      {"prism:h=1", "'side'"},
      {"box:at=0,0,0", "'size'"},
      {"box:size=1,2", "'size'"},  // wrong value count
      {"box:size=1,2,3,4", "'size'"},
      {"sphere:r=1,2", "'r'"},
      {"sphere:r=1,at=1,2", "'at'"},
      {"sphere:r=1,rot=45", "'rot'"},
      {"sphere:r=1,scale=1,2", "'scale'"},
      {"sphere:r=abc", "'r'"},  // non-numeric
      {"sphere:r=1x", "'r'"},
      {"sphere:r=0x10", "'r'"},
      {"sphere:r=nan", "'r'"},
      {"sphere:r=inf", "'r'"},
      {"sphere:r=1,at=0,y,0", "'at'"},
      {"sphere:r=", "'r'"},    // empty value
      {"sphere:r=1,", "'r'"},  // stray comma
      {"sphere:r=1,,at=0,0,0", "'r'"},
      {"sphere:r=1,r=2", "'r'"},  // duplicate
      {"sphere:0.5", "key"},      // value without a key
      {"sphere:=0.5", "key"},
      {"sphere:r=0", "'r'"},  // out of range (the factory's check, re-sourced)
      {"sphere:r=-1", "'r'"},
      {"box:size=1,0,1", "'size'"},
      {"cylinder:r=1,h=-1", "'h'"},
      {"cone:r=-0.5,h=1", "'r'"},
      {"torus:R=0.1,r=0.2", "'r'"},  // minor radius must be below major
      {"torus:R=0.2,r=0.2", "'r'"},
      {"prism:side=0,h=1", "'side'"},
      {"capsule:r=0.1,h=0", "'h'"},
      {"sphere:r=1,scale=0", "'scale'"},
      {"sphere:r=1,scale=-2", "'scale'"},
  };
  for (const auto& b : bad) {
    SCOPED_TRACE(b.spec);
    try {
      parseSolidSpec(b.spec);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.source(), b.spec);
      EXPECT_NE(e.problem().find(b.mention), std::string::npos) << e.problem();
    }
  }
}

TEST(SolidSpec, MessagesAreUseful) {
  try {
    parseSolidSpec("cylinder:r=0.3,height=1");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "cylinder:r=0.3,height=1: unknown key 'height' for cylinder (keys: r, h, at, rot, scale)");
  }
  try {
    parseSolidSpec("box:size=1,2");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.problem(), "key 'size' takes 1 or 3 values, got 2");
  }
}

// Found by fuzz/fuzz_spec: a control character in the spec (a newline pasted into an argument) was
// copied into the message, which then took two lines.
TEST(SolidSpec, ControlCharactersAreEscapedInMessages) {
  for (const std::string& spec :
       {std::string("sm:sihd=:ca\n\0psuler", 20), std::string("sphere:r=\x01"), std::string("box:size=1\r\n,2")}) {
    try {
      parseSolidSpec(spec);
      ADD_FAILURE() << spec;
    } catch (const Error& e) {
      const std::string w = e.what();
      EXPECT_EQ(w.find_first_of(std::string("\n\r\0\x01", 4)), std::string::npos) << w;
    }
  }
  try {
    parseSolidSpec("sphere:r=x\ny");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "sphere:r=x\\x0ay: key 'r': 'x\\x0ay' is not a finite number");
  }
}

}  // namespace
}  // namespace lm
