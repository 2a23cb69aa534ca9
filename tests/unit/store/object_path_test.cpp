#include "store/object_path.hpp"

#include <gtest/gtest.h>

#include "store/error.hpp"

namespace demlab::store {
namespace {

TEST(ObjectPath, NormalisesLeadingSlash) {
    EXPECT_EQ(normalize_object_path("profiles/sigma21"), "/profiles/sigma21");
    EXPECT_EQ(normalize_object_path("/profiles/sigma21"), "/profiles/sigma21");
    EXPECT_EQ(normalize_object_path("/snapshots/0003/x-y_z.v2"), "/snapshots/0003/x-y_z.v2");
    EXPECT_EQ(normalize_object_path("/", /*allow_root=*/true), "/");
}

TEST(ObjectPath, RefusesTraversalAndOddCharacters) {
    for (const char* bad :
         {"", "/", "..", "/../etc/passwd", "/profiles/../x", "a//b", "a/", "./a", "/a/./b", "a b",
          "a\\b", "a%2e%2e", "a\nb", "é", "a:b", "a;rm", "~user"}) {
        EXPECT_FALSE(is_valid_object_path(bad)) << bad;
        try {
            normalize_object_path(bad);
            ADD_FAILURE() << "accepted " << bad;
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), codes::bad_path) << bad;
            EXPECT_NE(std::string(e.what()).find("is invalid"), std::string::npos);
        }
    }
}

TEST(ObjectPath, RefusesOverlongPaths) {
    EXPECT_TRUE(is_valid_object_path(std::string(kMaxObjectPathLength, 'a')));
    EXPECT_FALSE(is_valid_object_path(std::string(kMaxObjectPathLength + 1, 'a')));
}

TEST(ObjectPath, DotsInsideNamesAreFine) {
    EXPECT_TRUE(is_valid_object_path("/a.b/c..d/...e"));  // only whole "." / ".." components
}

TEST(ObjectPath, ParentAndSnapshotGroup) {
    EXPECT_EQ(parent_object_path("/a/b/c"), "/a/b");
    EXPECT_EQ(parent_object_path("/a"), "/");
    EXPECT_EQ(snapshot_group(3), "/snapshots/0003");
    EXPECT_EQ(snapshot_group(9999), "/snapshots/9999");
    EXPECT_THROW(snapshot_group(10000), Error);
    EXPECT_THROW(snapshot_group(-1), Error);
}

}  // namespace
}  // namespace demlab::store
