#pragma once

#include <string>
#include <vector>

namespace pcl
{
namespace grasp_envelope
{

/** \brief A set of output files written all or nothing.
 *
 * Each output is first written to a temporary file in its own directory (add() names it; the
 * temporary keeps the output's extension, so writers that choose the format by extension work
 * unchanged). commit() checks every temporary (checkWrittenFile(): a PLY, PCD or PNG cut short by
 * a full disk or a file-size limit is refused), flushes it to the disk (fsync), then renames all
 * of them onto their outputs and flushes the directories. If any step fails, every temporary is
 * removed and the outputs that were already renamed are put back, so the old files stay as they
 * were: a run's outputs are complete or untouched. An uncommitted set removes its temporaries
 * when destroyed.
 *
 * \code
 * pcl::grasp_envelope::AtomicOutputSet out;
 * if (!volume->save (out.add (prefix + ".tsdf")) || !pcl::saveMesh (out.add (prefix + ".ply"), mesh)
 *     || !out.commit (&error))
 *   return fail (error);
 * \endcode */
class AtomicOutputSet
{
public:
  AtomicOutputSet () = default;
  AtomicOutputSet (const AtomicOutputSet&) = delete;
  AtomicOutputSet& operator= (const AtomicOutputSet&) = delete;
  /** \brief Removes the temporaries of an uncommitted set. */
  ~AtomicOutputSet ();

  /** \brief Registers the output \a path and returns the temporary file to write instead (in
   * the same directory, hidden, with the same extension). Adding a path twice returns the same
   * temporary. */
  std::string add (const std::string& path);

  /** \brief Registers the output \a path with a temporary \a temporary already written by the
   * caller (on the same file system as \a path, for example in a scratch folder inside the
   * output folder): commit() checks it and renames it onto \a path like the others. */
  void adopt (const std::string& path, const std::string& temporary);

  /** \brief Writes \a contents to the temporary of \a path (adding it), every write checked.
   * \param[in] path the output
   * \param[in] contents the bytes to write
   * \param[out] error the reason on failure (disk full, file-size limit, permissions)
   * \return false on failure */
  bool write (const std::string& path, const std::string& contents, std::string* error = nullptr);

  /** \brief Removes \a path when the set is committed (an output this run no longer makes, which
   * would be stale beside the new ones). Nothing happens if the commit fails. */
  void removeOnCommit (const std::string& path);

  /** \brief Checks, flushes and renames every temporary onto its output (see the class).
   * \param[out] error the reason on failure; the outputs are then untouched
   * \return false on failure */
  bool commit (std::string* error = nullptr);

  /** \brief Removes every temporary; the outputs stay untouched. */
  void discard ();

  /** \brief The outputs added so far, in order. */
  std::vector<std::string> outputs () const;

private:
  struct Entry
  {
    std::string path;
    std::string temporary;
  };
  std::vector<Entry> entries_;
  std::vector<std::string> remove_;
  bool committed_ = false;
};

/** \brief Writes \a contents to \a path through an AtomicOutputSet of one file: the old file
 * stays untouched unless the new one is complete and on the disk.
 * \param[in] path the output
 * \param[in] contents the bytes to write
 * \param[out] error the reason on failure
 * \return false on failure */
bool writeFileAtomically (const std::string& path, const std::string& contents, std::string* error = nullptr);

/** \brief Checks that a written file is complete for its format, by its extension: a binary PLY
 * holds every element its header declares, an ASCII PLY or PCD as many data lines as declared, a
 * binary PCD the declared points, a compressed PCD its compressed block, a PNG ends with its IEND
 * chunk. Files of other extensions are only checked to exist.
 * \param[in] path the file
 * \param[out] error the reason on failure ("... is cut short ...")
 * \return false when the file is missing, unreadable or incomplete */
bool checkWrittenFile (const std::string& path, std::string* error = nullptr);

} // namespace grasp_envelope
} // namespace pcl
